#include "run/session.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "campaign/campaign_file.h"
#include "store/file_facts.h"
#include "campaign/model.h"
#include "io/chunk_codec.h"
#include "io/hdf5_file.h"
#include "sim/scenario_file.h"
#include "util/rng.h"
#include "util/vmath.h"
#include "util/error.h"
#include "util/hash.h"
#include "util/utc_time.h"

namespace ftcmc::campaign {

namespace {

std::atomic<bool> g_stop{false};  // set by SIGINT/SIGTERM and by a failed journal write
std::atomic<int> g_signals{0};

void on_stop_signal(int) {
  g_stop.store(true);
  if (g_signals.fetch_add(1) >= 1) {
    static const char msg[] = "\nftcmc: still writing the completed runs; it stops once they are safe\n";
    [[maybe_unused]] const ssize_t n = ::write(2, msg, sizeof msg - 1);  // async-signal-safe, best effort
  }
}

// Rewrites a partial output file's rows as a journal (a temporary name, then renamed), so that a
// partial file whose journal is gone can be resumed. A kill during the rewrite leaves no journal.
void journal_from_output(const std::string& out, const std::string& jpath, const CampaignSpec& c, const JournalHeader& h) {
  H5CampaignStream src(out, c);
  // Its rows would go on with runs that measure what they did not: one file, two builds' metrics.
  if (src.predates_added_metrics())
    throw InputError(out, 0, "", "was started by the previous ftcmc build, which did not measure recovered and time_outside: resume it with "
                                 "that build, or start the campaign again");
  const std::string tmp = io::temporary_path(jpath);
  const io::CleanupOnSignal cleanup(tmp);
  {
    JournalWriter w(tmp, h, false, 0);
    std::vector<RunRecord> block;
    while (src.next(1024, block))
      for (const auto& r : block) w.append(r);
    w.sync();
  }
  std::error_code ec;
  std::filesystem::rename(tmp, jpath, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw IoError("cannot rename " + tmp + " to " + jpath);
  }
}

// The runs of [begin, end) with a variant missing, the first few of them and their number.
std::string missing_runs(const Bits& done, long begin, long end, std::uint64_t V, std::size_t max_shown = 20) {
  std::string s;
  std::size_t n = 0;
  for (long k = begin; k < end; ++k)
    for (std::uint64_t v = 0; v < V; ++v)
      if (!done.test(static_cast<std::uint64_t>(k - begin) * V + v)) {
        if (n++ < max_shown) s += (s.empty() ? "" : ", ") + std::to_string(k);
        break;
      }
  if (n > max_shown) s += ", ... (" + std::to_string(n) + " in all)";
  return s;
}

}  // namespace

bool stop_requested() { return g_stop.load(); }
void request_stop() { g_stop.store(true); }

StopSignals::StopSignals() {
  g_stop.store(false);
  g_signals.store(0);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

std::string lock_path(const std::string& out) { return io::lock_path(out); }

std::optional<int> resumed_history_codec(const std::string& out) {
  std::error_code ec;
  const auto valid = [](int codec) { return codec == io::kSzip || (codec >= 0 && codec <= 9); };
  const std::string jpath = campaign::journal_path(out);
  if (std::filesystem::exists(jpath, ec)) {
    try {
      const JournalScan js = scan_journal_header(jpath);
      if (!js.empty) return valid(js.header.history_level) ? std::optional<int>(js.header.history_level) : std::nullopt;
      // A journal killed before its header counts as none: the partial file's tables say.
    } catch (const InputError&) {
      return std::nullopt;  // a foreign journal: the session refuses it with its own message
    }
  }
  if (!std::filesystem::exists(out, ec)) return std::nullopt;
  try {
    return history_codec(io::H5Reader(out));
  } catch (const InputError&) {
    // Not an HDF5 file: the session says so.
  }
  return std::nullopt;
}

OutputSession::OutputSession(const CampaignSpec& c, const SessionOptions& o)
    : c_(c), o_(o), jpath_(campaign::journal_path(o.out)) {
  namespace fs = std::filesystem;
  const RunRange& range = o_.range;
  const auto V = static_cast<std::uint64_t>(c.variants.size());

  // Provenance: the campaign hash binds the journal to the effective campaign and scenario.
  prov_.command = o.command;
  prov_.simd = o.simd;
  prov_.range = range;
  prov_.hash = campaign_text_hash(c.effective_text, c.scenario_text);
  std::vector<std::string> inputs{c.path, c.scenario_path};
  {
    const sim::Scenario base = c.model->base();
    prov_.aircraft_text = c.model->aircraft_text();
    prov_.kprime_text = c.model->kprime_text();
    inputs.push_back(base.aircraft.source_path);
    inputs.push_back(base.aircraft.icing_kprime_path);
  }

  // Nothing is removed or written before the paths are checked and the output is ours alone.
  if (io::is_companion_name(o.out))
    throw InputError(escaped_excerpt(o.out, 200), 0, "--out",
                     "is named like the journal, lock or temporary file of another output (*.journal, *.lock, *.tmp-PID); give another name");
  for (const std::string& p : {o.out, jpath_, lock_path(o.out)}) io::check_output_path(p, inputs, "--out");
  lock_ = std::make_unique<io::FileLock>(lock_path(o.out), o.out, "--out");

  JournalHeader& hdr = header_;
  hdr.campaign_hash = prov_.hash;
  // The journal's schema also names the build's transcendental functions: a journal of a build whose
  // results differ in their last bits is not resumed into one file with this build's.
  hdr.schema_hash = record_schema_hash() ^ stream_hash(vm::kMathName);
  hdr.created = utc_now();
  hdr.dims = static_cast<std::uint32_t>(c.dispersions.size());
  hdr.variants = static_cast<std::uint32_t>(V);
  hdr.channels = static_cast<std::uint32_t>(sim::closed_loop_channels().size());
  hdr.history_width = c.output.history_width;
  hdr.history_level = c.output.compression;
  hdr.run_begin = static_cast<std::uint64_t>(range.begin);
  hdr.run_end = static_cast<std::uint64_t>(range.end);
  hdr.extra = static_cast<std::uint32_t>(c.extra_columns.size());

  std::error_code ec;
  // A journal that holds nothing (killed or out of space before its header) counts as none.
  auto has_journal = [&] { return fs::exists(jpath_, ec) && !scan_journal_header(jpath_).empty; };
  // --force starts a new journal; an old output stays until the new one is renamed over it, so that
  // a kill before that leaves it whole (and a reader of it meanwhile reads it).
  if (o.force) fs::remove(jpath_, ec);
  bool journal_found = has_journal();
  const bool out_exists = fs::exists(o.out, ec);
  if (!o.resume && !o.force && out_exists)
    throw InputError(o.out, 0, "--out", "output exists; pass --resume to continue it or --force to overwrite");
  if (!o.resume && !o.force && journal_found)
    throw InputError(o.out, 0, "--out", "the journal " + jpath_ + " of an interrupted " + o.tool +
                                            " is there; pass --resume to continue it or --force to start again");
  if (!journal_found) fs::remove(jpath_, ec);
  if (o.resume && !journal_found && out_exists) {
    // Assembled earlier: complete (its journal removed), or partial with its journal lost.
    const io::H5Reader f(o.out);
    const std::string hash = hash_text(prov_.hash);
    const auto fh = f.attribute_if("/", "hash");
    if (!fh) throw InputError(o.out, 0, "--resume", "is not an ftcmc campaign file (no hash attribute)");
    if (*fh != hash)
      throw InputError(o.out, 0, "--resume", "belongs to another campaign (its hash " + escaped_excerpt(*fh) + ", this one " + hash +
                                                 "): another campaign file, --runs, --seed or --set, or another FMU at fmu.path or the FMU at another path (both are pinned)");
    // The file's run range, as a message names it.
    const auto file_runs = [&] {
      const auto b = io::parse_integer(f.attribute_if("/", "run_begin").value_or("0"));
      const auto e = io::parse_integer(f.attribute_if("/", "run_end").value_or(std::to_string(c.runs)));
      return b && e && *e > *b ? runs_text(static_cast<long>(*b), static_cast<long>(*e)) : std::string("a damaged run range");
    };
    if (f.attribute("/", "complete") == "1") {
      if (c.design != Design::Points &&
          (f.attribute_if("/", "run_begin").value_or("0") != std::to_string(range.begin) ||
           f.attribute_if("/", "run_end").value_or(std::to_string(c.runs)) != std::to_string(range.end)))
        throw InputError(o.out, 0, "--resume", "holds " + file_runs() + ", not this shard's " + runs_text(range.begin, range.end));
      already_complete_ = true;
      if (!o.quiet) std::fprintf(stderr, "ftcmc %s: %s is complete; nothing to resume\n", o.tool, o.out.c_str());
      return;
    }
    if (c.design == Design::Points)
      throw InputError(o.out, 0, "--resume", "is an incomplete search file without its journal; start it again with --force");
    if (f.attribute_if("/", "run_begin").value_or("0") != std::to_string(range.begin) ||
        f.attribute_if("/", "run_end").value_or(std::to_string(c.runs)) != std::to_string(range.end))
      throw InputError(o.out, 0, "--resume", "holds " + file_runs() + ", not this shard's " + runs_text(range.begin, range.end));
    hdr.created = f.attribute("/", "created");
    journal_from_output(o.out, jpath_, c, hdr);
    journal_found = true;
  }
  // Accepted: only now is anything removed. Temporary files of writers that died (kill -9 during an
  // assembly) are never read; a live writer's are never touched.
  io::remove_stale_temporaries(o.out);
  io::remove_stale_temporaries(jpath_);
  done_ = Bits(static_cast<std::uint64_t>(range.end - range.begin) * V);
  std::uint64_t valid_end = 0;
  resuming_ = o.resume && journal_found;
  if (resuming_) {
    const JournalHeader jh = scan_journal_header(jpath_).header;
    if (jh.campaign_hash != prov_.hash)
      throw InputError(o.out, 0, "--resume", "the journal " + jpath_ +
                                               " belongs to a different campaign (hash differs: another campaign file, --runs, --seed or --set, or another FMU at fmu.path or the FMU at another path: both are pinned)");
    if (jh.schema_hash != hdr.schema_hash)
      throw InputError(o.out, 0, "--resume", "the journal " + jpath_ + " was written by an ftcmc build with other metrics or other transcendental functions (this build: " + vm::kMathName + "); resume it with that build, or start again with --force");
    if (jh.dims != hdr.dims || jh.variants != hdr.variants || jh.channels != hdr.channels || jh.run_begin != hdr.run_begin ||
        jh.run_end != hdr.run_end || jh.history_width != hdr.history_width || jh.history_level != hdr.history_level ||
        jh.extra != hdr.extra)
      throw InputError(o.out, 0, "--resume", "the journal " + jpath_ + " describes another layout of runs");
    const JournalStream js(jpath_, hdr);
    hdr.created = jh.created;
    valid_end = js.scan().valid_end;
    done_ = js.present();
    if (!js.scan().damaged.empty()) {
      std::uint64_t bytes = 0;
      for (const auto& d : js.scan().damaged) bytes += d.end - d.begin;
      std::fprintf(stderr,
                   "ftcmc %s: the journal %s has %zu damaged region(s), %llu bytes, skipped; every intact record is kept. "
                   "Runs without an intact record (lost in the damage, or not flown before the stop), flown now: %s\n",
                   o.tool, jpath_.c_str(), js.scan().damaged.size(), static_cast<unsigned long long>(bytes),
                   c.design == Design::Points ? "those the search asks for again"
                                              : missing_runs(done_, range.begin, range.end, V).c_str());
    }
  }
  prov_.created = hdr.created;
  journal_.emplace(jpath_, hdr, resuming_, valid_end);
}

OutputSession::~OutputSession() = default;

void OutputSession::close_journal() { journal_.reset(); }

AssemblyReport OutputSession::assemble(std::optional<RunRange> rows, const std::function<void(io::H5Writer&)>& add) {
  // From what the journal really holds (also, partial, after an interrupt, so the completed runs can
  // be read). Complete only if every (run, variant) is there exactly once.
  const RunRange range = rows.value_or(o_.range);
  CampaignProvenance prov = prov_;
  prov.range = range;
  try {
    JournalStream src(jpath_, header_);
    const AssemblyReport ar = assemble_campaign(o_.out, src, c_, campaign_attributes(c_, prov), range, add);
    if (ar.complete) {
      std::error_code ec;
      std::filesystem::remove(jpath_, ec);
    }
    return ar;
  } catch (const std::exception& e) {
    throw IoError(std::string("cannot write ") + o_.out + ": " + e.what() + io::free_space_note(o_.out) + ". Every completed run is kept in " +
                  jpath_ + "; free some space and run the same command with --resume to write it");
  }
}

}  // namespace ftcmc::campaign
