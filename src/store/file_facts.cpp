#include "store/file_facts.h"

#include <cstdio>
#include <limits>

#include "campaign/design.h"
#include "store/output.h"
#include "campaign/spec.h"
#include "io/ini.h"
#include "util/error.h"
#include "util/hash.h"
#include "sim/closed_loop.h"
#include "store/layout.h"

namespace ftcmc::campaign {

std::string FileFacts::describe() const {
  switch (kind) {
    case Kind::Campaign: return design + " campaign";
    case Kind::Shard: return design + " campaign shard " + std::to_string(shard_index) + " of " + std::to_string(shard_count);
    case Kind::Merged: return design + " campaign merged from shards";
    case Kind::Search:
      return search == "subset" ? "subset simulation search (ftcmc rare --method subset)"
             : search == "ce"   ? "cross-entropy importance sampling search (ftcmc rare --method ce)"
             : search == "is"   ? "importance sampling search around a search file's failures (ftcmc rare --method is)"
                                : "falsification search (ftcmc falsify)";
  }
  return "";
}

std::uint64_t campaign_text_hash(const std::string& effective_text, const std::string& scenario_text) {
  const std::string hashed = effective_text + "\n--scenario--\n" + scenario_text;
  return fnv1a64(hashed.data(), hashed.size());
}

std::string hash_text(std::uint64_t hash) {
  char h[20];
  std::snprintf(h, sizeof h, "%016llx", static_cast<unsigned long long>(hash));
  return h;
}

FileFacts read_file_facts(const io::H5Reader& f) {
  const std::string& file = f.path();
  auto bad = [&](const std::string& what) -> void { throw InputError(file, 0, "", what); };
  const auto version = f.attribute_if("/", "format_version");
  if (!version || !f.has(layout::kRun) || !f.attribute_if("/", "campaign_effective"))
    bad("not an ftcmc campaign output (no format_version, /runs or stored campaign)");
  if (*version != "1") bad("campaign file format version '" + escaped_excerpt(*version) + "'; this ftcmc reads version 1");
  const std::string effective = f.attribute("/", "campaign_effective");
  if (f.attribute("/", "hash") != hash_text(campaign_text_hash(effective, f.attribute("/", "scenario_text"))))
    bad("its stored campaign and scenario texts do not match its hash: the file was edited or damaged");

  // The campaign as stored: what the attributes must repeat.
  FileFacts x;
  std::string seed;
  try {
    const io::IniDoc doc = io::IniDoc::parse_string(effective, file + ":campaign_effective");
    io::IniReader r(doc);
    x.design = r.string("campaign.design");
    x.runs = static_cast<long>(r.integer("campaign.runs", 1, kMaxRuns));
    seed = std::to_string(r.integer("campaign.seed", 0, std::numeric_limits<long long>::max()));
    x.variants = r.list("campaign.variants");
    if (x.design == "points") x.search = r.string("campaign.search");
    for (const auto& e : doc.entries()) {
      if (e.key.rfind("dispersions.", 0) == 0) x.keys.push_back(e.key.substr(12));
      if (e.key != "campaign.seed") x.up_to_seed += e.key + " = " + e.value + "\n";
    }
  } catch (const InputError& e) {
    bad(std::string("its stored campaign cannot be read: ") + e.what());
  }
  x.seed = seed;
  for (const char* text : {"scenario_text", "aircraft_text", "kprime_text", "schema_hash"})
    x.up_to_seed += std::string("--") + text + "--\n" + f.attribute_if("/", text).value_or("") + "\n";
  if (x.design == "saltelli") {
    x.base_points = x.runs;
    const double total = static_cast<double>(x.runs) * static_cast<double>(saltelli_rows(x.keys.size()));
    if (x.keys.empty() || total > static_cast<double>(kMaxRuns)) bad("its stored Saltelli campaign has no run count");
    x.runs = static_cast<long>(total);
  } else if (x.design != "mc" && x.design != "lhs" && x.design != "sobol" && x.design != "points") {
    bad("its stored campaign has design '" + escaped_excerpt(x.design) + "'");
  }
  auto joined = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& e : v) s += (s.empty() ? "" : ",") + e;
    return s;
  };
  const std::pair<const char*, std::string> derived[] = {
      {"runs", std::to_string(x.runs)}, {"design", x.design}, {"seed", seed}, {"variants", joined(x.variants)}, {"dispersed_keys", joined(x.keys)}};
  for (const auto& [name, want] : derived) {
    const auto got = f.attribute_if("/", name);
    if (!got || *got != want)
      bad(std::string("its attribute '") + name + "' = '" + escaped_excerpt(got.value_or("(none)")) + "' is not the stored campaign's ('" +
          escaped_excerpt(want) + "'): the file was edited");
  }
  if (x.design == "saltelli" && f.attribute_if("/", "base_points").value_or("") != std::to_string(x.base_points))
    bad("its attribute 'base_points' is not the stored campaign's (" + std::to_string(x.base_points) + ")");

  // The runs it holds.
  auto whole = [&](const char* name) -> long {
    const auto v = io::parse_integer(f.attribute("/", name));
    if (!v || *v < 0 || *v > 2 * static_cast<long long>(kMaxRuns)) bad(std::string("the root attribute '") + name + "' is not a whole number");
    return static_cast<long>(*v);
  };
  x.run_begin = f.attribute_if("/", "run_begin") ? whole("run_begin") : 0;
  x.run_end = f.attribute_if("/", "run_end") ? whole("run_end") : x.runs;
  if (!(x.run_begin < x.run_end && x.run_end <= x.runs)) bad("the run range attributes are not a range of the campaign's runs");
  const bool has_index = f.attribute_if("/", "shard_index").has_value(), has_count = f.attribute_if("/", "shard_count").has_value();
  if (has_index != has_count) bad("has one of the attributes shard_index and shard_count without the other");
  if (has_index) {
    const long i = whole("shard_index"), n = whole("shard_count");
    if (n < 1 || n > x.runs || i >= n || x.run_begin != static_cast<long>(static_cast<long long>(i) * x.runs / n) ||
        x.run_end != static_cast<long>(static_cast<long long>(i + 1) * x.runs / n))
      bad("its " + runs_text(x.run_begin, x.run_end) + " are not those of shard " + std::to_string(i) + " of " + std::to_string(n) +
          " in a campaign of " + std::to_string(x.runs) + " runs");
    x.shard_index = static_cast<int>(i), x.shard_count = static_cast<int>(n);
  }
  const std::string complete = f.attribute("/", "complete");
  if (complete != "0" && complete != "1") bad("the root attribute 'complete' is neither 0 nor 1");
  x.complete = complete == "1";
  x.kind = x.design == "points" ? FileFacts::Kind::Search
           : has_index         ? FileFacts::Kind::Shard
           : f.attribute_if("/", "merged_from") ? FileFacts::Kind::Merged
                                                : FileFacts::Kind::Campaign;
  // A search's file holds its evaluations 0..n-1, n at most its budget.
  if (x.kind == FileFacts::Kind::Search && (x.run_begin != 0 || has_index)) bad("a search's file with a run range of a shard");
  x.rows = f.length(layout::kRun);
  const std::size_t want = static_cast<std::size_t>(x.run_end - x.run_begin) * x.variants.size();
  if (x.rows > want)
    bad("/runs holds " + std::to_string(x.rows) + " rows, more than its " + runs_text(x.run_begin, x.run_end) + " x " +
        std::to_string(x.variants.size()) + " variants");
  // A search is complete when it has finished, with at most its budget of rows; a campaign only
  // with every (run, variant) of its range.
  if (x.complete && x.kind != FileFacts::Kind::Search && x.rows != want)
    bad("says complete, but /runs holds " + std::to_string(x.rows) + " rows for its " + runs_text(x.run_begin, x.run_end) + " x " +
        std::to_string(x.variants.size()) + " variants (" + std::to_string(want) + "): the file was edited or damaged");
  return x;
}

std::optional<int> history_codec(const io::H5Reader& f) {
  const std::string first = layout::kTimeseriesPrefix + sim::closed_loop_channels().front().name;
  return f.has(first) ? f.row_codec(first) : std::nullopt;
}

}  // namespace ftcmc::campaign
