#include "store/merge.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "store/file_facts.h"
#include "store/journal.h"
#include "store/output.h"
#include "store/record.h"
#include "store/stored.h"
#include "io/hdf5_file.h"
#include "io/ini.h"
#include "io/paths.h"
#include "util/error.h"
#include "store/layout.h"

namespace ftcmc::campaign {

namespace {

namespace fs = std::filesystem;

struct Shard {
  std::string path;
  std::map<std::string, std::string> attrs;
  long begin = 0, end = 0;
  int index = -1, count = 0;
  std::size_t rows = 0, history_rows = 0;
};

// The root attributes every shard of one campaign shares with the single-process file.
const char* kShared[] = {"format_version", "ftcmc_version", "git_commit", "campaign", "campaign_text", "campaign_effective",
                         "scenario", "scenario_text", "aircraft_text", "kprime_text", "hash", "schema_hash", "seed",
                         "design", "runs", "variants", "dispersed_keys"};

Shard read_shard(const std::string& path) {
  Shard s;
  s.path = path;
  const io::H5Reader f(path);
  const FileFacts x = read_file_facts(f);  // the stored campaign's hash, attributes, range and rows checked
  for (const char* a : kShared) {
    const auto v = f.attribute_if("/", a);
    if (!v) throw InputError(path, 0, "", std::string("not an ftcmc campaign file of this format (no attribute '") + a + "')");
    s.attrs[a] = *v;
  }
  for (const char* a : {"created", "command", "complete", "run_begin", "run_end", "shard_index", "shard_count", "base_points", "math", "simd"})
    if (const auto v = f.attribute_if("/", a)) s.attrs[a] = *v;
  if (x.kind == FileFacts::Kind::Search)
    throw InputError(path, 0, "", "is the file of a search (falsify or rare), not a campaign shard: searches are not sharded");
  if (!x.complete) throw InputError(path, 0, "", "is incomplete (complete = 0): continue that shard with --resume first");
  std::error_code ec;
  if (fs::exists(journal_path(path), ec) && !scan_journal_header(journal_path(path)).empty)
    throw InputError(path, 0, "", "has a journal beside it (" + journal_path(path) + "): that shard is still running or was interrupted");
  s.begin = x.run_begin;
  s.end = x.run_end;
  s.index = x.shard_index;
  s.count = x.shard_count;
  s.rows = x.rows;
  if (f.has(layout::kIndexRun)) s.history_rows = f.length(layout::kIndexRun);
  return s;
}

// The shard files in order, one after the other, as one record stream.
class ShardStream : public RecordStream {
 public:
  ShardStream(const std::vector<Shard>& shards, const CampaignSpec& c) : shards_(shards), c_(c) {}
  std::size_t size() const override {
    std::size_t n = 0;
    for (const auto& s : shards_) n += s.rows;
    return n;
  }
  std::size_t with_history() const override {
    std::size_t n = 0;
    for (const auto& s : shards_) n += s.history_rows;
    return n;
  }
  bool next(std::size_t n, std::vector<RunRecord>& out) override {
    out.clear();
    while (at_ < shards_.size()) {
      if (!current_) current_ = std::make_unique<H5CampaignStream>(shards_[at_].path, c_);
      if (current_->next(n, out)) return true;
      current_.reset();
      ++at_;
    }
    return false;
  }

 private:
  const std::vector<Shard>& shards_;
  const CampaignSpec& c_;
  std::size_t at_ = 0;
  std::unique_ptr<H5CampaignStream> current_;
};

std::string range_text(long b, long e) { return runs_text(b, e); }

}  // namespace

MergeReport merge_shards(const MergeOptions& o) {
  if (o.inputs.empty()) throw InputError("", 0, "", "give the shard files (or their folder)");
  // The files: each argument, or the *.h5 files of a folder (the output itself left out).
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& in : o.inputs) {
    if (fs::is_directory(in, ec)) {
      std::vector<std::string> found;
      for (const auto& e : fs::directory_iterator(in, ec)) {
        const std::string p = e.path().string();
        if (e.is_regular_file(ec) && e.path().extension() == ".h5" && !(fs::exists(o.out, ec) && fs::equivalent(p, o.out, ec)))
          found.push_back(p);
      }
      if (found.empty()) throw InputError(in, 0, "", "folder holds no .h5 file");
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else {
      files.push_back(in);
    }
  }
  for (std::size_t i = 0; i < files.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (fs::exists(files[i], ec) && fs::equivalent(files[i], files[j], ec))
        throw InputError(files[i], 0, "", "is given twice (also as " + files[j] + ")");
  // The output is ours alone before anything is read or written: the same lock as a campaign's, and
  // an existing output refused without --force whoever wrote it.
  const io::OutputClaim claim(o.out, files, "--out", o.force);

  std::vector<Shard> shards;
  for (const auto& f : files) shards.push_back(read_shard(f));
  const Shard& first = shards.front();
  for (const auto& s : shards) {
    if (s.attrs.at("hash") != first.attrs.at("hash"))
      throw InputError(s.path, 0, "", "belongs to another campaign than " + first.path + " (campaign hash " + s.attrs.at("hash") + " vs " +
                                          first.attrs.at("hash") + ")");
    if (s.attrs.at("schema_hash") != first.attrs.at("schema_hash"))
      throw InputError(s.path, 0, "", "was written by an ftcmc build with other metrics than " + first.path + " (schema hash differs)");
    for (const char* a : kShared)
      if (s.attrs.at(a) != first.attrs.at(a))
        throw InputError(s.path, 0, "", std::string("its attribute '") + a + "' differs from " + first.path + "'s");
  }
  if (!schema_hash_readable(first.attrs.at("schema_hash")))
    throw InputError(first.path, 0, "", "was written by an ftcmc build with other metrics than this one (schema hash differs): merge with that build");

  // The campaign, from the first shard's stored texts (every shard's are the same: same hash), whose
  // run count, variants and keys read_file_facts found the attributes to repeat.
  const io::H5Reader f(first.path);
  const StoredCampaign stored(f);
  const CampaignSpec& spec = stored.spec();
  // The run ranges must tile [0, runs): overlaps and gaps named, with the shards that cover a gap.
  std::sort(shards.begin(), shards.end(), [](const Shard& a, const Shard& b) { return a.begin < b.begin; });
  const long runs = spec.runs;
  int count = 0;
  for (const auto& s : shards) count = std::max(count, s.count);
  std::vector<std::pair<long, long>> gaps;
  long covered = 0;
  for (const auto& s : shards) {
    if (s.begin < covered) {
      const auto prev = std::find_if(shards.begin(), shards.end(), [&](const Shard& p) { return p.end > s.begin && &p != &s && p.begin <= s.begin; });
      throw InputError(s.path, 0, "", "overlaps " + (prev != shards.end() ? prev->path : std::string("another shard")) + " (" +
                                          range_text(s.begin, std::min(covered, s.end)) + " in both)");
    }
    if (s.begin > covered) gaps.emplace_back(covered, s.begin);
    covered = s.end;
  }
  if (covered < runs) gaps.emplace_back(covered, runs);
  if (!gaps.empty()) {
    std::string msg = "the shards leave runs out:";
    for (const auto& [b, e] : gaps) {
      msg += "\n  " + range_text(b, e);
      if (count > 0) {
        std::string idx;
        for (int i = 0; i < count; ++i) {
          const long lo = static_cast<long>(static_cast<long long>(i) * runs / count), hi = static_cast<long>(static_cast<long long>(i + 1) * runs / count);
          if (lo < e && hi > b) idx += (idx.empty() ? "" : ",") + std::to_string(i);
        }
        msg += ": shard " + idx + " of " + std::to_string(count) + " (e.g. sbatch --array=" + idx + " ...)";
      }
    }
    msg += "\nthe files given:";
    for (const auto& s : shards) msg += "\n  " + s.path + ": " + range_text(s.begin, s.end);
    throw InputError("", 0, "", msg);
  }

  std::map<std::string, std::string> attrs;
  for (const char* a : kShared) attrs[a] = first.attrs.at(a);
  if (first.attrs.count("base_points")) attrs["base_points"] = first.attrs.at("base_points");
  std::string created = first.attrs.count("created") ? first.attrs.at("created") : "";
  for (const auto& s : shards)
    if (s.attrs.count("created") && s.attrs.at("created") < created) created = s.attrs.at("created");
  attrs["created"] = created;  // the earliest shard's start
  // The rows are written in this build's layout (a previous build's shards: its later metrics NaN).
  attrs["schema_hash"] = record_schema_hex();
  attrs["command"] = o.command;
  attrs["run_begin"] = "0";
  attrs["run_end"] = std::to_string(runs);
  std::string from;
  for (const auto& s : shards) from += (from.empty() ? "" : "\n") + s.path;
  attrs["merged_from"] = from;
  // The shards share their build (git_commit), so their math, unless a tree was edited: refused then.
  // Their SIMD lanes may differ, not their bits.
  for (const auto& s : shards)
    if ((s.attrs.count("math") ? s.attrs.at("math") : "") != (first.attrs.count("math") ? first.attrs.at("math") : ""))
      throw InputError(s.path, 0, "", "was written with other transcendental functions than " + first.path + " (attribute math): their rows differ in the last bits");
  if (first.attrs.count("math")) attrs["math"] = first.attrs.at("math");
  std::string simd;
  for (const auto& s : shards)
    if (s.attrs.count("simd") && ("; " + simd + "; ").find("; " + s.attrs.at("simd") + "; ") == std::string::npos)
      simd += (simd.empty() ? "" : "; ") + s.attrs.at("simd");
  if (!simd.empty()) attrs["simd"] = simd;
  for (const auto& [k, v] : law_provenance_attributes(spec)) attrs[k] = v;  // the FMU the shards flew (pinned: same hash)
  ShardStream stream(shards, spec);
  try {
    const AssemblyReport ar = assemble_campaign(o.out, stream, spec, attrs, RunRange{0, runs}, {}, /*require_complete=*/true);
    return {ar.records, static_cast<int>(shards.size()), runs};
  } catch (const IoError& e) {
    throw IoError(std::string("cannot write ") + o.out + ": " + e.what() + io::free_space_note(o.out) + "; the shards are unchanged");
  }
}

}  // namespace ftcmc::campaign
