#include "io/campaign_file.h"

#include <filesystem>
#include <sstream>

#include "io/paths.h"
#include "io/scenario_file.h"
#include "util/error.h"

namespace ftcmc::io {

namespace {

bool is_campaign_key(const std::string& k) {
  for (const char* p : {"campaign.", "dispersions.", "failure.", "output."})
    if (k.rfind(p, 0) == 0) return true;
  return false;
}

sim::Variant parse_variant(const std::string& v, IniReader& r) {
  if (v == "ndi") return sim::Variant::Ndi;
  if (v == "ndi_rbf") return sim::Variant::NdiRbf;
  if (v == "ndi_ndo") return sim::Variant::NdiNdo;
  if (v == "ndi_rbf_ndo") return sim::Variant::NdiRbfNdo;
  r.fail("campaign.variants", "'" + v + "' is not one of: ndi, ndi_rbf, ndi_ndo, ndi_rbf_ndo");
}

}  // namespace

sim::Scenario campaign_scenario(const campaign::CampaignSpec& c, const std::vector<std::pair<std::string, std::string>>& ov,
                                sim::Variant v, std::uint64_t run, SourceCache* cache) {
  IniDoc doc = IniDoc::parse_string(c.scenario_text, c.scenario_path);
  for (const auto& [k, val] : ov) doc.set(k, val);
  sim::Scenario s = read_scenario(doc, parent_dir(c.scenario_path), cache);
  s.controller.variant = v;
  s.seed = c.seed;
  s.run_index = run;
  s.log_rate_hz = std::min(c.output.log_rate_hz, s.control_rate_hz);
  return s;
}

campaign::CampaignSpec read_campaign(const IniDoc& doc, const std::string& base_dir, SourceCache* cache) {
  IniReader r(doc);
  campaign::CampaignSpec c;
  c.path = doc.name();
  c.text = doc.text();
  c.effective_text = doc.effective_text();

  const std::string scen = r.string("campaign.scenario");
  try {
    const std::string local = (std::filesystem::path(base_dir) / scen).string();
    c.scenario_path = std::filesystem::exists(local) && !std::filesystem::is_directory(local) ? local : resolve_scenario(scen);
  } catch (const InputError& e) {
    r.fail("campaign.scenario", std::string("scenario not found: ") + e.what());
  }
  c.scenario_text = cache ? cache->text(c.scenario_path) : "";
  if (c.scenario_text.empty()) {
    const IniDoc sd = IniDoc::parse_file(c.scenario_path);
    c.scenario_text = sd.text();
  }

  const double runs = r.number("campaign.runs");
  if (!(runs >= 1) || runs != std::floor(runs) || runs > 1e8) r.fail("campaign.runs", "must be a whole number >= 1");
  c.runs = static_cast<long>(runs);
  const double seed = r.number("campaign.seed");
  if (seed < 0 || seed != std::floor(seed) || seed > 9.007e15) r.fail("campaign.seed", "must be a whole number >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  try {
    c.design = campaign::parse_design(r.string("campaign.design"));
  } catch (const std::invalid_argument& e) {
    r.fail("campaign.design", e.what());
  }
  {
    std::stringstream ss(r.string("campaign.variants"));
    for (std::string v; std::getline(ss, v, ',');) {
      v = trim(v);
      if (v.empty()) continue;
      const sim::Variant var = parse_variant(v, r);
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
  const std::string hist = r.string_or("output.histories", "failures");
  std::stringstream hs(hist);
  for (std::string item; std::getline(hs, item, ',');) {
    item = trim(item);
    if (item == "failures") o.retention.failures = true;
    else if (item == "all") o.retention.all = true;
    else if (item == "none") continue;
    else if (item.rfind("first:", 0) == 0 || item.rfind("every:", 0) == 0) {
      const auto v = parse_number(item.substr(6));
      if (!v || *v < 1 || *v != std::floor(*v)) r.fail("output.histories", "'" + item + "': expects a whole number >= 1");
      (item[0] == 'f' ? o.retention.first : o.retention.every) = static_cast<long>(*v);
    } else {
      r.fail("output.histories", "'" + item + "' is not one of: failures, all, none, first:K, every:M");
    }
  }
  o.log_rate_hz = r.number_or("output.log_rate", o.log_rate_hz);
  if (!(o.log_rate_hz > 0)) r.fail("output.log_rate", "must be > 0");
  const double comp = r.number_or("output.compression", o.compression);
  if (comp < 0 || comp > 9 || comp != std::floor(comp)) r.fail("output.compression", "deflate level must be 0..9");
  o.compression = static_cast<int>(comp);
  const std::string f32 = r.string_or("output.float32", "true");
  if (f32 != "true") r.fail("output.float32", "histories are stored as float32; only 'true' is supported");

  // [failure]: scenario keys failure.* for every run.
  for (const auto& e : doc.entries())
    if (e.key.rfind("failure.", 0) == 0) {
      c.scenario_overrides.emplace_back(e.key, e.value);
      (void)r.string(e.key);
    }
  // Scenario keys set for every run (--set of a non-campaign key).
  for (const auto& e : doc.entries())
    if (!is_campaign_key(e.key)) {
      c.scenario_overrides.emplace_back(e.key, e.value);
      (void)r.string(e.key);
    }

  // Dispersions.
  for (const auto& e : doc.entries()) {
    if (e.key.rfind("dispersions.", 0) != 0) continue;
    campaign::Dispersion d;
    d.key = e.key.substr(12);
    d.line = e.line;
    if (d.key == "aircraft.file" || d.key.rfind("seeds.", 0) == 0 || d.key == "controller.variant")
      r.fail(e.key, "this key cannot be dispersed (the variants and seeds are the campaign's own)");
    try {
      d.dist = campaign::parse_distribution(e.value);
    } catch (const std::invalid_argument& ex) {
      r.fail(e.key, ex.what());
    }
    (void)r.string(e.key);
    c.dispersions.push_back(d);
  }
  r.finish();

  // Probe: the base scenario with the campaign's own overrides, then each dispersion at the ends of
  // its support, must all be valid scenarios.
  try {
    IniDoc sd = IniDoc::parse_string(c.scenario_text, c.scenario_path);
    for (const auto& [k, v] : c.scenario_overrides) sd.set(k, v);
    (void)read_scenario(sd, parent_dir(c.scenario_path), cache);
  } catch (const InputError& e) {
    for (const auto& en : doc.entries())
      if (en.key == e.key() || en.key == "failure." + e.key()) throw InputError(en.origin, en.line, en.key, e.what());
    throw InputError(c.path, 0, "campaign.scenario", std::string("the scenario is invalid: ") + e.what());
  }
  for (const auto& d : c.dispersions) {
    for (const std::string& v : d.dist.probe_values()) {
      IniDoc sd = IniDoc::parse_string(c.scenario_text, c.scenario_path);
      for (const auto& [k, val] : c.scenario_overrides) sd.set(k, val);
      sd.set(d.key, v);
      try {
        (void)read_scenario(sd, parent_dir(c.scenario_path), cache);
      } catch (const InputError& e) {
        const IniEntry* en = doc.find("dispersions." + d.key);
        const std::string what = e.key() == d.key ? e.what() : std::string(e.what());
        throw InputError(en ? en->origin : c.path, en ? en->line : 0, "dispersions." + d.key,
                         d.dist.text + " reaches " + v + ", which the scenario refuses: " + what);
      }
    }
  }
  return c;
}

campaign::CampaignSpec load_campaign(const std::string& name_or_path, const CampaignOverrides& ov, SourceCache* cache) {
  const std::string path = resolve_data_file(name_or_path, "", ".ini", "campaign");
  IniDoc doc = IniDoc::parse_file(path);
  std::string extra;
  for (const auto& [k, v] : ov.sets) {
    doc.set(k, v);
    extra += "\n# --set " + k + "=" + v;
  }
  if (ov.runs >= 0) {
    doc.set("campaign.runs", std::to_string(ov.runs));
    extra += "\n# --runs " + std::to_string(ov.runs);
  }
  if (ov.seed >= 0) {
    doc.set("campaign.seed", std::to_string(ov.seed));
    extra += "\n# --seed " + std::to_string(ov.seed);
  }
  campaign::CampaignSpec c = read_campaign(doc, parent_dir(path), cache);
  c.text += extra;
  return c;
}

}  // namespace ftcmc::io
