#include "campaign/campaign_file.h"
#include "campaign/keys.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "campaign/model.h"
#include "io/chunk_codec.h"
#include "io/paths.h"
#include "sim/scenario_file.h"
#include "util/error.h"

namespace ftcmc::campaign {

using namespace io;  // the generic adapters: INI, HDF5, paths

namespace {

bool is_campaign_key(const std::string& k) {
  for (const char* p : {"campaign.", "dispersions.", "failure.", "output.", "search."})
    if (k.rfind(p, 0) == 0) return true;
  return false;
}

const std::string& parse_variant(const std::string& v, IniReader& r) {
  const auto& laws = control::controller_registry();
  if (!laws.find(v)) r.fail("campaign.variants", "'" + escaped_excerpt(v) + "' is not a registered controller (" + laws.names() + ")");
  return v;
}

// The scenario text with the given overrides applied, each keeping its origin.
IniDoc scenario_doc(const campaign::CampaignSpec& c, const std::vector<campaign::ScenarioOverride>& ov) {
  IniDoc doc = IniDoc::parse_string(c.scenario_text, c.scenario_path);
  for (const auto& o : ov) doc.set(o.key, o.value, o.origin, o.line);
  return doc;
}

// A refused scenario, re-located to the campaign entry that set the key it names (the scenario's
// own key, or failure.* written in [failure]).
[[noreturn]] void relocate(const InputError& e, const IniDoc& campaign_doc, const std::string& what) {
  for (const auto& en : campaign_doc.entries())
    if (!e.key().empty() && (en.key == e.key() || en.key == "failure." + e.key() || en.key == "dispersions." + e.key()))
      throw InputError(en.origin, en.line, en.key, what + e.message());
  throw InputError(campaign_doc.name(), 0, "campaign.scenario", "the scenario is invalid: " + std::string(e.what()));
}

}  // namespace

std::string run_scenario_text(const campaign::CampaignSpec& c, const std::vector<campaign::ScenarioOverride>& ov) {
  return scenario_doc(c, ov).effective_text();
}

sim::Scenario campaign_scenario(const campaign::CampaignSpec& c, const std::vector<double>& u, std::uint32_t vi, std::uint64_t run) {
  return c.model->scenario(c.dispersions, u, run, vi);
}

campaign::CampaignSpec read_campaign(const IniDoc& doc, const std::string& base_dir, model::SourceCache* cache,
                                     bool search_file) {
  IniReader r(doc);
  campaign::CampaignSpec c;
  c.path = doc.name();
  c.text = doc.text();
  c.effective_text = doc.effective_text();
  {  // The stored text must read back as this campaign, or replay would fly another one.
    const IniDoc back = IniDoc::parse_string(c.effective_text, doc.name());
    bool same = back.entries().size() == doc.entries().size();
    for (const auto& e : doc.entries()) {
      const IniEntry* b = back.find(e.key);
      same = same && b && b->value == e.value;
    }
    if (!same) throw InputError(doc.name(), 0, "", "the campaign does not survive being written out and read back (a key or value an INI file cannot hold)");
  }

  const std::string scen = r.string("campaign.scenario");
  try {
    const std::string local = (std::filesystem::path(base_dir) / scen).string();
    std::error_code ec;
    c.scenario_path = std::filesystem::is_regular_file(local, ec) ? local : sim::resolve_scenario(scen);
  } catch (const InputError& e) {
    r.fail("campaign.scenario", std::string("scenario not found: ") + e.what());
  }
  c.scenario_text = cache ? cache->text(c.scenario_path) : "";
  if (c.scenario_text.empty()) {
    const IniDoc sd = IniDoc::parse_file(c.scenario_path);
    c.scenario_text = sd.text();
  }

  // Runs are indexed by 32-bit journal fields and laid out per variant in memory by the summary.
  c.runs = static_cast<long>(r.integer("campaign.runs", 1, campaign::kMaxRuns));
  c.seed = static_cast<std::uint64_t>(r.integer("campaign.seed", 0, std::numeric_limits<long long>::max()));
  try {
    c.design = campaign::parse_design(r.string("campaign.design"));
  } catch (const std::invalid_argument& e) {
    r.fail("campaign.design", e.what());
  }
  if (c.design == Design::Points) {
    // What falsify and rare record of their searches; a campaign file asks for a design instead.
    if (!search_file) r.fail("campaign.design", "'points' is not one of: mc, lhs, sobol, saltelli");
    c.search = r.string("campaign.search");
    if (c.search != "falsify" && c.search != "subset" && c.search != "ce" && c.search != "is")
      r.fail("campaign.search", "'" + escaped_excerpt(c.search) + "' is not one of: falsify, subset, ce, is");
    for (const auto& e : doc.entries())
      if (e.key.rfind("search.", 0) == 0) c.search_options.emplace_back(e.key.substr(7), r.string(e.key));
  } else {
    for (const auto& e : doc.entries())
      if (e.key.rfind("search.", 0) == 0 || e.key == "campaign.search")
        r.fail(e.key, "is written by falsify and rare into their files; a campaign does not take it");
  }
  {
    for (const std::string& v : r.list("campaign.variants")) {
      const std::string& var = parse_variant(v, r);
      for (auto x : c.variants)
        if (x == var) r.fail("campaign.variants", "variant '" + v + "' listed twice");
      c.variants.push_back(var);
    }
    if (c.variants.empty()) r.fail("campaign.variants", "list at least one variant");
  }

  // Output options.
  auto& o = c.output;
  o.retention = {};
  o.retention.failures = false;
  for (const std::string& item : r.list_or("output.histories", {"failures"})) {
    if (item == "failures") o.retention.failures = true;
    else if (item == "all") o.retention.all = true;
    else if (item == "none") continue;
    else if (item.rfind("first:", 0) == 0 || item.rfind("every:", 0) == 0) {
      const auto v = parse_integer(item.substr(6));
      if (!v || *v < 1 || *v > campaign::kMaxRuns)
        r.fail("output.histories", "'" + escaped_excerpt(item) + "': expects a whole number in [1, " + std::to_string(campaign::kMaxRuns) + "]");
      (item[0] == 'f' ? o.retention.first : o.retention.every) = static_cast<long>(*v);
    } else {
      r.fail("output.histories", "'" + escaped_excerpt(item) + "' is not one of: failures, all, none, first:K, every:M");
    }
  }
  o.log_rate_hz = r.number_or("output.log_rate", o.log_rate_hz);
  if (!(o.log_rate_hz > 0 && o.log_rate_hz <= 1e5)) r.fail("output.log_rate", "must be in (0, 1e5] Hz");
  // SZIP by default: it encodes the histories 2.5 times faster than deflate level 1 at the same size,
  // and every HDF5 built with its SZIP filter (Debian's and so its h5py, MATLAB's) decodes it;
  // deflate stays a choice for readers without it (bench/README.md "Output cost").
  const std::string codec = r.string_or("output.compression", "szip");
  if (codec == "szip") o.compression = io::kSzip;
  else if (const auto level = parse_integer(codec); level && *level >= 0 && *level <= 9) o.compression = static_cast<int>(*level);
  else r.fail("output.compression", "'" + escaped_excerpt(codec) + "' is not szip or a deflate level 0..9");
  const std::string f32 = r.string_or("output.float32", "true");
  if (f32 != "true") r.fail("output.float32", "histories are stored as float32; only 'true' is supported");

  // Scenario keys for every run: [failure] and --set of a non-campaign key.
  for (const auto& e : doc.entries())
    if (e.key.rfind("failure.", 0) == 0 || !is_campaign_key(e.key)) {
      c.scenario_overrides.push_back({e.key, e.value, e.origin, e.line});
      (void)r.string(e.key);
    }

  // Dispersions.
  for (const auto& e : doc.entries()) {
    if (e.key.rfind("dispersions.", 0) != 0) continue;
    campaign::Dispersion d;
    d.key = e.key.substr(12);
    d.origin = e.origin;
    d.line = e.line;
    // A file records the texts of the files it flew (for replay from the file alone), one of each.
    if (const auto why = why_not_dispersible(d.key)) r.fail(e.key, "cannot be dispersed: " + *why);
    for (const auto& so : c.scenario_overrides) {
      if (so.key != d.key) continue;
      std::string where = so.origin;
      if (so.line > 0) where.append(":").append(std::to_string(so.line));
      r.fail(e.key, std::string("is also set to '").append(so.value).append("' (").append(where).append("): a key is either set or dispersed"));
    }
    try {
      d.dist = campaign::parse_distribution(e.value);
    } catch (const std::invalid_argument& ex) {
      r.fail(e.key, ex.what());
    }
    (void)r.string(e.key);
    c.dispersions.push_back(d);
  }
  r.finish();
  for (const auto& d : c.dispersions) {
    std::pair<int, int> gate{-1, -1};
    if (const auto g = sim::fault_mode_gate(d.key)) {
      for (std::size_t m = 0; m < c.dispersions.size(); ++m) {
        const Distribution& mode = c.dispersions[m].dist;
        if (c.dispersions[m].key != g->first || mode.kind != Distribution::Kind::Choice) continue;
        const auto it = std::find(mode.choices.begin(), mode.choices.end(), g->second);
        gate = {static_cast<int>(m), it == mode.choices.end() ? -1 : static_cast<int>(it - mode.choices.begin())};
      }
    }
    c.active_under.push_back(gate);
  }
  if (c.design == Design::Points) c.extra_columns = search_columns(c.search, c.dispersions);
  if (c.design == Design::Saltelli) {
    // runs is N, the number of base points: each gives d + 2 runs.
    if (c.dispersions.empty()) r.fail("campaign.design", "a Saltelli design needs at least one dispersed key");
    c.base_points = c.runs;
    const double total = static_cast<double>(c.runs) * static_cast<double>(saltelli_rows(c.dispersions.size()));
    if (total > static_cast<double>(kMaxRuns))
      r.fail("campaign.runs", std::to_string(c.runs) + " base points x " + std::to_string(saltelli_rows(c.dispersions.size())) +
                                  " rows exceed " + std::to_string(kMaxRuns) + " runs");
    c.runs = static_cast<long>(total);
  }

  // The campaign compiled once: the scenario read with the campaign's own keys, each dispersion a
  // setter. Every run's scenario is made from it.
  try {
    c.model = std::make_shared<const CampaignModel>(c, cache);
  } catch (const InputError& e) {
    relocate(e, doc, "");
  }
  {
    // A law that loads a file pins it (an FMU: its absolute path and SHA-256): the values go into the
    // effective text, and so into the campaign's hash, which resume, merge and replay compare.
    const sim::Scenario base = c.model->base();
    IniDoc pinned = doc;
    bool changed = false;
    for (const std::string& v : c.variants) {
      const auto it = base.controller.configured.find(v);
      if (it == base.controller.configured.end()) continue;
      for (const auto& [k, val] : it->second.pinned) {
        const IniEntry* e = pinned.find(k);
        if (e && e->value == val) continue;
        pinned.set(k, val, e ? e->origin : doc.name(), e ? e->line : 0);
        changed = true;
      }
    }
    if (changed) return read_campaign(pinned, base_dir, cache, search_file);
  }

  // A drawn fault mode must have its family: written in the scenario or dispersed here.
  for (const auto& d : c.dispersions) {
    if (d.dist.kind != Distribution::Kind::Choice) continue;
    for (const auto& mode : d.dist.choices) {
      const auto family = sim::fault_mode_family(c.model->base_draft(), d.key, mode);
      if (!family || family->written ||
          std::any_of(c.dispersions.begin(), c.dispersions.end(), [&](const Dispersion& e) { return e.key == family->key; }))
        continue;
      r.fail("dispersions." + d.key,
             "draws mode " + mode + ", but " + family->key + " is neither set in the scenario nor dispersed: that mode would fly no fault");
    }
  }

  // Probes, before any run: the base scenario with the campaign's own overrides, each dispersion at
  // the ends of its support, and every pair of dispersions at the corners of their supports (an onset
  // and an end dispersed across each other), must all be valid scenarios. A history too large for the
  // journal is refused too.
  std::map<std::string, std::size_t> index_of;
  for (std::size_t j = 0; j < c.dispersions.size(); ++j) index_of[c.dispersions[j].key] = j;
  auto probe = [&](const std::vector<campaign::ScenarioOverride>& extra) {
    std::vector<std::pair<std::size_t, std::string>> values;
    for (const auto& o : extra) values.emplace_back(index_of.at(o.key), o.value);
    sim::Scenario s = c.model->probe(values);
    // Every law the campaign flies meets its own check here, not only the scenario's own law.
    std::vector<campaign::ScenarioOverride> ov = c.scenario_overrides;
    ov.insert(ov.end(), extra.begin(), extra.end());
    const IniDoc sdoc = scenario_doc(c, ov);
    IniReader sr(sdoc);
    for (const std::string& v : c.variants) sim::check_law_settings(*control::controller_registry().find(v), s, sr);
    s.log_rate_hz = std::min(c.output.log_rate_hz, s.control_rate_hz);
    // The history width is the longest run's: history_samples grows with the duration, whose
    // extremes are among the probes.
    c.output.history_width = std::max(c.output.history_width, static_cast<std::uint32_t>(sim::history_samples(s)));
    IniReader hr(doc);
    sim::check_history_size(s, campaign::kMaxRunHistoryBytes, sizeof(float), hr, "output.log_rate");
  };
  try {
    probe({});
  } catch (const InputError& e) {
    relocate(e, doc, "");
  }
  auto at = [&](const campaign::Dispersion& d, const std::string& v) { return campaign::ScenarioOverride{d.key, v, d.origin, d.line}; };
  for (const auto& d : c.dispersions)
    for (const std::string& v : d.dist.probe_values()) {
      try {
        probe({at(d, v)});
      } catch (const InputError& e) {
        throw InputError(d.origin, d.line, "dispersions." + d.key,
                         d.dist.text + " reaches " + v + ", which the scenario refuses: " +
                             (e.key() == d.key || e.key().empty() ? "" : "key '" + e.key() + "': ") + e.message());
      }
    }
  for (std::size_t i = 0; i < c.dispersions.size(); ++i)
    for (std::size_t j = i + 1; j < c.dispersions.size(); ++j) {
      const auto &a = c.dispersions[i], &b = c.dispersions[j];
      for (const std::string& va : a.dist.probe_values())
        for (const std::string& vb : b.dist.probe_values()) {
          try {
            probe({at(a, va), at(b, vb)});
          } catch (const InputError& e) {
            throw InputError(b.origin, b.line, "dispersions." + b.key,
                             b.dist.text + " and dispersions." + a.key + " = " + a.dist.text + " (line " + std::to_string(a.line) +
                                 ") can draw " + b.key + " = " + vb + " with " + a.key + " = " + va +
                                 ", which the scenario refuses: " + (e.key().empty() ? "" : "key '" + e.key() + "': ") + e.message() +
                                 "; narrow them so that every draw is valid");
          }
        }
    }
  // SZIP codes blocks of kSzipPixelsPerBlock samples: histories shorter than one deflate.
  if (c.output.compression == io::kSzip && c.output.history_width < io::kSzipPixelsPerBlock) c.output.compression = 1;
  return c;
}

campaign::CampaignSpec load_campaign(const std::string& name_or_path, const CampaignOverrides& ov, model::SourceCache* cache) {
  const std::string path = resolve_data_file(name_or_path, "", ".ini", "campaign");
  IniDoc doc = IniDoc::parse_file(path);
  std::string extra;
  for (const auto& [k, v] : ov.sets) {
    doc.set(k, v);
    extra += "\n# --set " + k + "=" + v;
  }
  if (ov.runs >= 0) {
    doc.set("campaign.runs", std::to_string(ov.runs), "--runs");
    extra += "\n# --runs " + std::to_string(ov.runs);
  }
  if (ov.seed >= 0) {
    doc.set("campaign.seed", std::to_string(ov.seed), "--seed");
    extra += "\n# --seed " + std::to_string(ov.seed);
  }
  campaign::CampaignSpec c = read_campaign(doc, parent_dir(path), cache);
  c.text += extra;
  return c;
}

}  // namespace ftcmc::campaign
