#include "campaign/spec.h"

namespace ftcmc::campaign {

std::vector<ScenarioOverride> run_overrides(const CampaignSpec& c, const std::vector<double>& u) {
  std::vector<ScenarioOverride> ov = c.scenario_overrides;
  for (std::size_t j = 0; j < c.dispersions.size(); ++j) {
    const Dispersion& d = c.dispersions[j];
    ov.push_back({d.key, d.dist.value_text(u[j]), c.path, d.line});
  }
  return ov;
}

}  // namespace ftcmc::campaign
