#pragma once
// Where a campaign's draws leave the data its models were fitted to. A model input with a documented
// data range declares it once here; a campaign whose design reaches past one is flown (a user may
// mean it) but warned, the fraction beyond recorded in its file and each row marked, so that a
// summary can split the runs inside from those outside (ftcmc summary --by beyond_validity).
#include <cstdint>
#include <string>
#include <vector>

#include "campaign/spec.h"
#include "sim/closed_loop.h"

namespace ftcmc::campaign {

/// A model input's data range: `value` of a scenario, valid while <= `limit`.
struct ValidityRange {
  const char* name;         ///< e.g. "icing severity eta_final x kprime_scale"
  const char* keys;         ///< the keys it is made of, as summary --by would write them
  double limit;
  const char* source;       ///< where the range is documented
  double (*value)(const sim::Scenario& s);
};
const std::vector<ValidityRange>& validity_ranges();

struct ValidityFinding {
  const ValidityRange* range = nullptr;
  long runs = 0, beyond = 0;  ///< of the runs checked
  double max_value = 0;
};
struct ValidityReport {
  std::vector<ValidityFinding> findings;  ///< one per range that some run passes
  std::vector<std::uint8_t> beyond;       ///< per run of the range checked: 1 if past any range
  long run_begin = 0, runs = 0;
  bool any() const { return !findings.empty(); }
  /// One line per finding: "icing severity ... > 0.4 in 37.5 % of the runs (375 of 1000; up to 0.6) ...".
  std::string text() const;
};

/// The design's runs [begin, end) held against every range (a search's points are chosen as it goes:
/// nothing is checked for them), from each run's drawn values as its scenario gets them
/// (CampaignModel::draft). A draw a key's setter refuses (an invalid_input row) is not counted; one that
/// only finalize's checks refuse is.
ValidityReport check_validity(const CampaignSpec& c, long begin, long end);
/// One scenario (ftcmc simulate): the lines of the ranges it passes, or none.
std::vector<std::string> scenario_validity(const sim::Scenario& s);

}  // namespace ftcmc::campaign
