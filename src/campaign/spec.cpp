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

namespace ftcmc::campaign {

std::vector<ExtraColumn> search_columns(const std::string& search, const std::vector<Dispersion>& dispersions) {
  std::vector<ExtraColumn> cols;
  for (const auto& d : dispersions)
    cols.push_back({coordinate_column(d.key), "1", "design coordinate in [0, 1) of " + d.key + " (the value is its inverse CDF)", false});
  if (search == "subset") {
    cols.push_back({"level", "1", "subset-simulation level (0: direct Monte Carlo; -1: the noise check's flights)", true});
    cols.push_back({"chain", "1", "level 0: the sample index; later levels: the Markov chain (its seed's index); noise check: the run flown again", true});
    cols.push_back({"step", "1", "step along the chain (0 at level 0); noise check: the fresh noise draw (1, 2, ...)", true});
    cols.push_back({"accepted", "1", "1: the chain moved to this point; 0: rejected (the chain stayed), or a noise check's flight", true});
  } else if (search == "ce" || search == "is") {
    cols.push_back({"stage", "1", "cross-entropy stage (the final sample: the number of stages; -1: the design-point search of --from)", true});
    cols.push_back({"final", "1", "1: one of the final sample the estimate is made from; 0: an adaptation stage's, or the design-point search's", true});
    cols.push_back({"log_weight", "1", "log of the importance weight phi(z) / h(z) of the density the point was drawn from", false});
    cols.push_back({"weight", "1", "the importance weight phi(z) / h(z); p_f is the mean of weight over the final rows that fail", false});
  } else if (search == "falsify") {
    cols.push_back({"phase", "1", "0: space-filling start (or random search), 1: optimiser", true});
    cols.push_back({"restart", "1", "the optimiser's start (its restart index; -1 in the start batch)", true});
  }
  return cols;
}

}  // namespace ftcmc::campaign
