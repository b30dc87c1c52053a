#include "campaign/model.h"

#include <algorithm>

#include "campaign/design.h"
#include "io/paths.h"
#include "util/error.h"

namespace ftcmc::campaign {

CampaignModel::CampaignModel(const CampaignSpec& c, model::SourceCache* cache)
    : variants_(c.variants), seed_(c.seed), saltelli_(c.design == Design::Saltelli),
      rows_per_base_(saltelli_rows(c.dispersions.size())), log_rate_hz_(c.output.log_rate_hz) {
  io::IniDoc doc = io::IniDoc::parse_string(c.scenario_text, c.scenario_path);
  for (const auto& o : c.scenario_overrides) doc.set(o.key, o.value, o.origin, o.line);
  base_ = sim::read_scenario_draft(doc, io::parent_dir(c.scenario_path), cache);
  {
    // The aircraft and k' table flown: the scenario's with the campaign's own overrides (--set
    // aircraft.file=..., [failure] keys), which every run applies; no file-naming key is dispersed.
    const sim::Scenario s = sim::finalize_scenario(base_);
    model::SourceCache local;
    model::SourceCache& texts = cache ? *cache : local;
    aircraft_text_ = texts.text(s.aircraft.source_path);
    kprime_text_ = texts.text(s.aircraft.icing_kprime_path);
  }
  for (const auto& d : c.dispersions) {
    try {
      setters_.emplace_back(d.key);
    } catch (const InputError& e) {
      throw InputError(d.origin, d.line, "dispersions." + d.key, "unknown key: not a key of the scenario, its aircraft or its laws");
    }
    using K = Distribution::Kind;
    numeric_.push_back(!((d.dist.kind == K::Choice || d.dist.kind == K::Const) && !d.dist.numeric_choices));
  }
}

sim::ScenarioDraft CampaignModel::draft(const std::vector<Dispersion>& dispersions, const std::vector<double>& u) const {
  sim::ScenarioDraft d = base_;
  for (std::size_t j = 0; j < setters_.size(); ++j) {
    const Distribution& dist = dispersions[j].dist;
    if (numeric_[j]) setters_[j].set(d, dist.value(u[j]));
    else setters_[j].set(d, dist.value_text(u[j]));
  }
  return d;
}

sim::Scenario CampaignModel::scenario(const std::vector<Dispersion>& dispersions, const std::vector<double>& u, std::uint64_t run,
                                      std::uint32_t vi) const {
  sim::Scenario s = sim::finalize_scenario(draft(dispersions, u));
  s.controller.variant = variants_[vi];
  s.seed = seed_;
  // Saltelli rows of one base point fly its noise: they differ only in the dispersed inputs.
  s.run_index = saltelli_ ? run / rows_per_base_ : run;
  s.log_rate_hz = std::min(log_rate_hz_, s.control_rate_hz);
  return s;
}

sim::Scenario CampaignModel::probe(const std::vector<std::pair<std::size_t, std::string>>& values) const {
  sim::ScenarioDraft d = base_;
  for (const auto& [j, text] : values) {
    const auto number = io::parse_number(text);
    if (numeric_[j] && number) setters_[j].set(d, *number);
    else setters_[j].set(d, text);
  }
  return sim::finalize_scenario(d);
}

}  // namespace ftcmc::campaign
