#pragma once
// A campaign: the base scenario, the design over the dispersed keys, the paired controller variants,
// the failure criteria and what to keep.
#include <cstdint>
#include <string>
#include <vector>

#include "campaign/design.h"
#include "campaign/distributions.h"
#include "sim/closed_loop.h"

namespace ftcmc::campaign {

struct Dispersion {
  std::string key;  ///< scenario key, e.g. faults.elevator.loe
  Distribution dist;
  int line = 0;     ///< in the campaign file
};

/// Which (run, variant) histories go to /timeseries: any that matches.
struct Retention {
  bool failures = true;
  bool all = false;
  long first = 0;  ///< runs 0 .. first-1
  long every = 0;  ///< runs divisible by every
  bool keep(long run, bool failed) const {
    return all || (failures && failed) || run < first || (every > 0 && run % every == 0);
  }
  bool any() const { return all || failures || first > 0 || every > 0; }
};

struct OutputOptions {
  Retention retention;
  double log_rate_hz = 20;  ///< stored histories: an overview; replay gives any run at the full rate
  int compression = 1;  ///< deflate level 0..9 (with shuffle); 1: most of the gain at a third of level 4's CPU
};

struct CampaignSpec {
  std::string path, text;                   ///< the campaign file and its text (with --set lines as comments)
  std::string effective_text;               ///< the campaign as run, overrides applied (parseable)
  std::string scenario_path, scenario_text;
  std::vector<std::pair<std::string, std::string>> scenario_overrides;  ///< failure.* and --set scenario keys
  long runs = 0;
  std::uint64_t seed = 0;
  Design design = Design::MonteCarlo;
  std::vector<sim::Variant> variants;
  std::vector<Dispersion> dispersions;
  OutputOptions output;
};

/// The scenario overrides of run k: each dispersed key at its design coordinate, in the key's units.
std::vector<std::pair<std::string, std::string>> run_overrides(const CampaignSpec& c, const std::vector<double>& u);

}  // namespace ftcmc::campaign
