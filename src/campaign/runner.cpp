#include "campaign/runner.h"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>

#include "campaign/campaign_file.h"
#include "io/chunk_codec.h"
#include "io/hdf5_file.h"
#include "campaign/output.h"
#include "campaign/journal.h"
#include "io/paths.h"
#include "sim/scenario_file.h"
#include "util/error.h"
#include "util/bits.h"
#include "util/hash.h"
#include "util/utc_time.h"

namespace ftcmc::campaign {

namespace {

std::atomic<bool> g_stop{false};  // set by SIGINT/SIGTERM and by a failed journal write

class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t cap) : cap_(cap) {}
  void push(RunRecord r) {
    std::unique_lock<std::mutex> l(m_);
    not_full_.wait(l, [&] { return q_.size() < cap_; });
    q_.push_back(std::move(r));
    not_empty_.notify_one();
  }
  /// False when closed and drained.
  bool pop(RunRecord& r) {
    std::unique_lock<std::mutex> l(m_);
    not_empty_.wait(l, [&] { return !q_.empty() || closed_; });
    if (q_.empty()) return false;
    r = std::move(q_.front());
    q_.pop_front();
    not_full_.notify_one();
    return true;
  }
  void close() {
    std::lock_guard<std::mutex> l(m_);
    closed_ = true;
    not_empty_.notify_all();
  }

 private:
  std::size_t cap_;
  std::mutex m_;
  std::condition_variable not_full_, not_empty_;
  std::deque<RunRecord> q_;
  bool closed_ = false;
};

std::string fmt_time(double s) {
  char b[32];
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return b;
}

}  // namespace

std::string journal_path(const std::string& out) { return out + ".journal"; }

DesignSampler campaign_sampler(const CampaignSpec& c) {
  return DesignSampler(c.design, c.seed, c.dispersions.size(), static_cast<std::size_t>(c.runs));
}

RunRecord simulate_run(const CampaignSpec& c, const DesignSampler& sampler, std::uint64_t k, std::uint32_t vi,
                       model::SourceCache& cache, bool keep_history, sim::ClosedLoopResult* full, bool full_rate,
                       const std::function<bool(std::int32_t)>* retain) {
  const std::vector<double> u = sampler.point(k);
  RunRecord rec;
  rec.run = static_cast<std::uint32_t>(k);
  rec.variant = vi;
  for (std::size_t j = 0; j < c.dispersions.size(); ++j) rec.inputs.push_back(c.dispersions[j].dist.value(u[j]));
  rec.t_fail = std::numeric_limits<double>::quiet_NaN();
  rec.metrics.fill(std::numeric_limits<double>::quiet_NaN());
  const auto t0 = std::chrono::steady_clock::now();
  try {
    sim::Scenario s = campaign::campaign_scenario(c, run_overrides(c, u), c.variants[vi], k, &cache);
    if (full_rate) s.log_rate_hz = s.control_rate_hz;  // the monitors, not the log, give the metrics
    sim::RunOptions opt;
    opt.log = keep_history;
    // The NDO gains depend only on the requested poles: design them once per thread and poles.
    thread_local std::vector<std::pair<observer::NdoDesignRequest, observer::NdoDesign>> designs;
    const auto& rq = s.controller.ndo;
    const auto same = [&](const observer::NdoDesignRequest& a) {
      return a.poles_per_channel == rq.poles_per_channel && a.match == rq.match && a.tolerance == rq.tolerance;
    };
    auto it = std::find_if(designs.begin(), designs.end(), [&](const auto& d) { return same(d.first); });
    if (it == designs.end()) {
      designs.emplace_back(rq, observer::design_ndo(rq));
      it = designs.end() - 1;
    }
    opt.ndo_design = &it->second;
    // A thread's workspace: the result and its history buffers are reused run after run.
    thread_local sim::ClosedLoopResult workspace;
    sim::ClosedLoopResult& r = full ? *full : workspace;
    sim::simulate_closed_loop(s, opt, r);
    rec.status = static_cast<std::int32_t>(r.status);
    rec.t_fail = r.t_fail_s;
    rec.reason = r.reason;
    rec.metrics = sim::metric_values(r);
    if (keep_history && retain && (*retain)(rec.status) && r.series.size() > 0) {
      // Each channel's row at the campaign's history width, NaN after the run's end, encoded as the
      // file's chunk here, on the worker.
      thread_local std::unique_ptr<io::ChunkEncoder> encoder;
      if (!encoder || encoder->level() != c.output.compression) encoder = std::make_unique<io::ChunkEncoder>(c.output.compression);
      thread_local std::vector<float> row;
      const std::size_t nch = r.series.channels().size(), width = c.output.history_width;
      rec.samples = static_cast<std::uint32_t>(std::min(r.series.size(), width));
      row.assign(width, std::numeric_limits<float>::quiet_NaN());
      rec.chunks.resize(nch);
      for (std::size_t ch = 0; ch < nch; ++ch) {
        const auto& col = r.series.column(ch);
        for (std::size_t i = 0; i < rec.samples; ++i) row[i] = static_cast<float>(col[i]);
        encoder->encode(row.data(), width, rec.chunks[ch]);
      }
    }
  } catch (const InputError& e) {
    // The drawn scenario breaks the scenario's rules (jointly, where the load-time probes of each
    // dispersion and pair could not see it): not flown, and not a failure of the law.
    rec.status = static_cast<std::int32_t>(sim::RunStatus::InvalidInput);
    rec.t_fail = 0;
    rec.reason = escaped_excerpt((e.key().empty() ? "" : e.key() + ": ") + e.message(), 95);
    rec.metrics[sim::kWallTimeMetric] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  } catch (const std::exception& e) {
    // Trim or NDO design failed: a result, not a crash. Nothing flew, so no criterion has a margin;
    // the run as a whole has none left (a failure).
    rec.status = static_cast<std::int32_t>(sim::RunStatus::SolverFailure);
    rec.t_fail = 0;
    rec.reason = escaped_excerpt(e.what(), 95);
    rec.metrics[static_cast<std::size_t>(sim::metric_index("safety_margin"))] = 0;
    rec.metrics[sim::kWallTimeMetric] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return rec;
}

namespace {
// The same parallel loop and queue, with a writer that only counts: for benchmarks of the output cost.
RunnerReport run_without_output(const CampaignSpec& c, const RunnerOptions& o, model::SourceCache& cache, RunnerReport rep,
                                std::chrono::steady_clock::time_point wall0) {
  const long V = static_cast<long>(c.variants.size());
  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency());
  BoundedQueue queue(static_cast<std::size_t>(4 * threads + 4));
  const DesignSampler sampler = campaign_sampler(c);
  std::atomic<long> n{0}, failed{0};
  std::thread writer([&] {
    RunRecord r;
    while (queue.pop(r)) {
      ++n;
      if (sim::is_failure(static_cast<sim::RunStatus>(r.status))) ++failed;
    }
  });
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long k = 0; k < c.runs; ++k)
    for (long v = 0; v < V; ++v)
      queue.push(simulate_run(c, sampler, static_cast<std::uint64_t>(k), static_cast<std::uint32_t>(v), cache, false));
  queue.close();
  writer.join();
  rep.simulations_done = n.load();
  rep.failures = failed.load();
  rep.complete = true;
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return rep;
}
}  // namespace

namespace {

// SIGINT/SIGTERM ask the campaign to stop: workers finish the run in hand, the writer records it, and
// the completed runs are assembled into a partial file. The handler stays installed until the file
// is written, so a second signal during the assembly cannot cut it short; it is only acknowledged.
class StopSignals {
 public:
  StopSignals() {
    g_stop.store(false);
    g_signals.store(0);
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }

 private:
  static void on_stop_signal(int) {
    g_stop.store(true);
    if (g_signals.fetch_add(1) >= 1) {
      static const char msg[] = "\nftcmc campaign: still writing the completed runs; it stops once they are safe\n";
      [[maybe_unused]] const ssize_t n = ::write(2, msg, sizeof msg - 1);  // async-signal-safe, best effort
    }
  }
  static inline std::atomic<int> g_signals{0};
  struct sigaction old_int_ {}, old_term_ {};
};

// Rewrites a partial output file's rows as a journal (a temporary name, then renamed), so that a
// partial file whose journal is gone can be resumed. A kill during the rewrite leaves no journal.
void journal_from_output(const std::string& out, const std::string& jpath, const CampaignSpec& c, const JournalHeader& h) {
  H5CampaignStream src(out, c);
  const std::string tmp = io::temporary_path(jpath);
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

std::string lock_path(const std::string& out) { return out + ".lock"; }

RunnerReport run_campaign(const CampaignSpec& c, const RunnerOptions& o, model::SourceCache& cache) {
  namespace fs = std::filesystem;
  RunnerReport rep;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::string jpath = journal_path(o.out);
  const long V = static_cast<long>(c.variants.size());
  const RunRange range = o.range.end > o.range.begin ? o.range : RunRange{0, c.runs};
  rep.total = (range.end - range.begin) * V;
  if (!o.write_output) return run_without_output(c, o, cache, rep, wall0);

  // Provenance: the campaign hash binds the journal to the effective campaign and scenario.
  CampaignProvenance prov;
  prov.command = o.command;
  prov.range = range;
  const std::string hashed = c.effective_text + "\n--scenario--\n" + c.scenario_text;
  prov.hash = fnv1a64(hashed.data(), hashed.size());
  std::vector<std::string> inputs{c.path, c.scenario_path};
  {
    io::IniDoc sd = io::IniDoc::parse_string(c.scenario_text, c.scenario_path);
    const sim::Scenario base = sim::read_scenario(sd, io::parent_dir(c.scenario_path), &cache);
    prov.aircraft_text = cache.text(base.aircraft.source_path);
    prov.kprime_text = cache.text(base.aircraft.icing_kprime_path);
    inputs.push_back(base.aircraft.source_path);
    inputs.push_back(base.aircraft.icing_kprime_path);
  }

  // Nothing is removed or written before the paths are checked and the output is ours alone.
  for (const std::string& p : {o.out, jpath, lock_path(o.out)}) io::check_output_path(p, inputs, "--out");
  const io::FileLock lock(lock_path(o.out), o.out, "--out");

  JournalHeader hdr;
  hdr.campaign_hash = prov.hash;
  hdr.schema_hash = record_schema_hash();
  hdr.created = utc_now();
  hdr.dims = static_cast<std::uint32_t>(c.dispersions.size());
  hdr.variants = static_cast<std::uint32_t>(V);
  hdr.channels = static_cast<std::uint32_t>(sim::closed_loop_channels().size());
  hdr.history_width = c.output.history_width;
  hdr.history_level = c.output.compression;
  hdr.run_begin = static_cast<std::uint64_t>(range.begin);
  hdr.run_end = static_cast<std::uint64_t>(range.end);

  std::error_code ec;
  // A journal that holds nothing (killed or out of space before its header) counts as none.
  auto has_journal = [&] { return fs::exists(jpath, ec) && !scan_journal_header(jpath).empty; };
  if (o.force) {
    fs::remove(o.out, ec);
    fs::remove(jpath, ec);
  }
  bool journal_found = has_journal();
  const bool out_exists = fs::exists(o.out, ec);
  if (!o.resume && (out_exists || journal_found))
    throw InputError(o.out, 0, "--out", "output exists; pass --resume to continue it or --force to overwrite");
  if (!journal_found) fs::remove(jpath, ec);
  if (o.resume && !journal_found && out_exists) {
    // Assembled earlier: complete (its journal removed), or partial with its journal lost.
    const io::H5Reader f(o.out);
    char hash[20];
    std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(prov.hash));
    const auto fh = f.attribute_if("/", "hash");
    if (!fh) throw InputError(o.out, 0, "--resume", "is not an ftcmc campaign file (no hash attribute)");
    if (*fh != hash)
      throw InputError(o.out, 0, "--resume", "belongs to another campaign (its hash " + escaped_excerpt(*fh) + ", this one " + hash +
                                                 "): another campaign file, --runs, --seed or --set");
    if (f.attribute_if("/", "run_begin").value_or("0") != std::to_string(range.begin) ||
        f.attribute_if("/", "run_end").value_or(std::to_string(c.runs)) != std::to_string(range.end))
      throw InputError(o.out, 0, "--resume", "holds runs " + f.attribute_if("/", "run_begin").value_or("0") + ".." +
                                                 f.attribute_if("/", "run_end").value_or(std::to_string(c.runs)) + ", not this shard's " +
                                                 std::to_string(range.begin) + ".." + std::to_string(range.end));
    if (f.attribute("/", "complete") == "1") {
      rep.complete = true;
      rep.already_complete = true;
      if (!o.quiet) std::fprintf(stderr, "ftcmc campaign: %s is complete; nothing to resume\n", o.out.c_str());
      return rep;
    }
    hdr.created = f.attribute("/", "created");
    journal_from_output(o.out, jpath, c, hdr);
    journal_found = true;
  }
  // Accepted: only now is anything removed. Temporary files of writers that died (kill -9 during an
  // assembly) are never read; a live writer's are never touched.
  io::remove_stale_temporaries(o.out);
  io::remove_stale_temporaries(jpath);
  Bits done(static_cast<std::uint64_t>(range.end - range.begin) * static_cast<std::uint64_t>(V));
  std::uint64_t valid_end = 0;
  const bool resuming = o.resume && journal_found;
  if (resuming) {
    const JournalHeader jh = scan_journal_header(jpath).header;
    if (jh.campaign_hash != prov.hash)
      throw InputError(o.out, 0, "--resume", "the journal " + jpath + " belongs to a different campaign (hash differs)");
    if (jh.schema_hash != hdr.schema_hash)
      throw InputError(o.out, 0, "--resume", "the journal " + jpath + " was written by an ftcmc build with other metrics; resume it with that build");
    if (jh.dims != hdr.dims || jh.variants != hdr.variants || jh.channels != hdr.channels || jh.run_begin != hdr.run_begin ||
        jh.run_end != hdr.run_end || jh.history_width != hdr.history_width || jh.history_level != hdr.history_level)
      throw InputError(o.out, 0, "--resume", "the journal " + jpath + " describes another layout of runs");
    const JournalStream js(jpath, hdr);
    hdr.created = jh.created;
    valid_end = js.scan().valid_end;
    done = js.present();
    if (!js.scan().damaged.empty()) {
      std::uint64_t bytes = 0;
      for (const auto& d : js.scan().damaged) bytes += d.end - d.begin;
      std::fprintf(stderr,
                   "ftcmc campaign: the journal %s has %zu damaged region(s), %llu bytes, skipped; every intact record is kept. "
                   "Runs without an intact record (lost in the damage, or not flown before the stop), flown now: %s\n",
                   jpath.c_str(), js.scan().damaged.size(), static_cast<unsigned long long>(bytes),
                   missing_runs(done, range.begin, range.end, static_cast<std::uint64_t>(V)).c_str());
    }
  }
  prov.created = hdr.created;
  const long already = static_cast<long>(done.count());
  auto is_done = [&](long k, long v) { return done.test(static_cast<std::uint64_t>(k - range.begin) * static_cast<std::uint64_t>(V) + static_cast<std::uint64_t>(v)); };

  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency());
  BoundedQueue queue(static_cast<std::size_t>(4 * threads + 4));
  const DesignSampler sampler = campaign_sampler(c);
  std::optional<JournalWriter> journal;
  journal.emplace(jpath, hdr, resuming, valid_end);
  const StopSignals signals;

  // The writer: the only thread that appends to the journal. A write that fails (disk full) stops the
  // campaign; the records written before it stay intact.
  std::atomic<long> written{0}, failed{0};
  std::mutex error_m;
  std::string writer_error;
  std::atomic<bool> has_error{false};
  auto fail_io = [&](const std::string& what) {
    const std::lock_guard<std::mutex> l(error_m);
    if (writer_error.empty()) writer_error = what;
    has_error.store(true);
    g_stop.store(true);
  };
  // The syncer flushes the journal to the disk once a second, off the writer's path: an fdatasync
  // can take 100 ms on a busy disk, and a writer waiting for it would stall the workers behind a full
  // queue. (A kill -9 loses nothing either way: the kernel has every written record.)
  std::mutex sync_m;
  std::condition_variable sync_cv;
  bool writing = true;
  std::thread syncer([&] {
    std::unique_lock<std::mutex> l(sync_m);
    while (writing) {
      sync_cv.wait_for(l, std::chrono::seconds(1), [&] { return !writing; });
      try {
        journal->sync();
      } catch (const std::exception& e) {
        fail_io(e.what());
      }
    }
  });
  std::thread writer([&] {
    RunRecord r;
    auto last_line = std::chrono::steady_clock::now();
    const bool tty = ::isatty(2);
    while (queue.pop(r)) {
      if (has_error.load()) continue;  // drain, so that no worker blocks
      try {
        journal->append(r);
      } catch (const std::exception& e) {
        fail_io(e.what());
        continue;
      }
      ++written;
      if (sim::is_failure(static_cast<sim::RunStatus>(r.status))) ++failed;
      const auto now = std::chrono::steady_clock::now();
      if (!o.quiet && (tty ? now - last_line > std::chrono::milliseconds(200) : now - last_line > std::chrono::seconds(10))) {
        last_line = now;
        const double el = std::chrono::duration<double>(now - wall0).count();
        const long n = written.load(), tot = rep.total - already;
        const double rate = n / std::max(el, 1e-9);
        const double eta = (tot - n) / std::max(rate, 1e-9);
        const int width = 30, fill = static_cast<int>(width * static_cast<double>(n) / std::max(tot, 1L));
        if (tty)
          std::fprintf(stderr, "\r[%.*s%*s] %ld/%ld sims, %ld failed, %.1f sims/s, ETA %s   ", fill,
                       "##############################", width - fill, "", n + already, rep.total, failed.load() , rate, fmt_time(eta).c_str());
        else
          std::fprintf(stderr, "ftcmc campaign: %ld/%ld sims, %ld failed, %.1f sims/s, ETA %s\n", n + already, rep.total,
                       failed.load(), rate, fmt_time(eta).c_str());
        std::fflush(stderr);
      }
    }
  });

  // The workers: dynamic schedule over the range's runs; each run flies every missing variant on the
  // same draw.
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long k = range.begin; k < range.end; ++k) {
    if (g_stop.load()) continue;
    for (long v = 0; v < V; ++v) {
      if (is_done(k, v)) continue;
      if (g_stop.load()) break;
      // The history is kept only if retained; failures are known only afterwards, so record it when
      // failures are retained and drop it from passing runs.
      const bool may_keep = c.output.retention.all || c.output.retention.failures || k < c.output.retention.first ||
                            (c.output.retention.every > 0 && k % c.output.retention.every == 0);
      const std::function<bool(std::int32_t)> retain = [&](std::int32_t st) {
        return c.output.retention.keep(k, sim::is_failure(static_cast<sim::RunStatus>(st)));
      };
      queue.push(simulate_run(c, sampler, static_cast<std::uint64_t>(k), static_cast<std::uint32_t>(v), cache, may_keep, nullptr,
                              false, &retain));
    }
  }
  queue.close();
  writer.join();
  {
    const std::lock_guard<std::mutex> l(sync_m);
    writing = false;
  }
  sync_cv.notify_all();
  syncer.join();
  if (!has_error.load()) {
    try {
      journal->sync();
    } catch (const std::exception& e) {
      fail_io(e.what());
    }
  }
  journal.reset();
  if (!o.quiet && ::isatty(2)) std::fprintf(stderr, "\n");

  rep.simulations_done = written.load();
  rep.failures = failed.load();
  rep.interrupted = g_stop.load() && !has_error.load();
  if (has_error.load())
    throw IoError(writer_error + io::free_space_note(jpath) + ". The " + std::to_string(already + rep.simulations_done) + " runs recorded before are kept in " +
                  jpath + "; free some space and continue with --resume");

  // Assemble the HDF5 file from what the journal really holds (also, partial, after an interrupt, so
  // the completed runs can be read). Complete only if every (run, variant) is there exactly once.
  try {
    JournalStream src(jpath, hdr);
    const AssemblyReport ar = assemble_campaign(o.out, src, c, campaign_attributes(c, prov), range);
    rep.complete = ar.complete;
    rep.records = ar.records;
  } catch (const std::exception& e) {
    throw IoError(std::string("cannot write ") + o.out + ": " + e.what() + io::free_space_note(o.out) + ". Every completed run is kept in " + jpath +
                  "; free some space and run the same command with --resume to write it");
  }
  if (rep.complete) fs::remove(jpath, ec);
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return rep;
}

}  // namespace ftcmc::campaign
