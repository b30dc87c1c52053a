#include "campaign/spec.h"

namespace ftcmc::campaign {

std::vector<std::pair<std::string, std::string>> run_overrides(const CampaignSpec& c, const std::vector<double>& u) {
  std::vector<std::pair<std::string, std::string>> ov = c.scenario_overrides;
  for (std::size_t j = 0; j < c.dispersions.size(); ++j) ov.emplace_back(c.dispersions[j].key, c.dispersions[j].dist.value_text(u[j]));
  return ov;
}

}  // namespace ftcmc::campaign
