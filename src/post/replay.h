#pragma once
// Replay: one run of a campaign file flown again from the file alone (the campaign, scenario,
// aircraft and icing-table texts it stores), compared input by input and metric by metric with the
// file's row.
#include <optional>
#include <string>
#include <vector>

#include "store/record.h"
#include "sim/closed_loop.h"

namespace ftcmc::campaign {

struct ReplayResult {
  long run = 0;
  std::string variant;
  RunRecord record;                  ///< as replayed
  bool row_found = false;            ///< the file holds a row for (run, variant): always, or replay_run refuses
  std::vector<std::string> differences;  ///< "name: file X, replay Y" for each input, metric or status that differs
  sim::ClosedLoopResult full;        ///< the replayed run at the control rate
  sim::Scenario scenario;            ///< as replayed
  std::string scenario_text;         ///< the run's scenario as flown (the file's, with the campaign's overrides and the run's values)
  std::string aircraft_text, kprime_text;  ///< the file's: the aircraft and k' table flown
  std::string file_math;             ///< the file's `math` attribute (empty: written with libm, before it existed)
};

/// Flies run k of `file` (for `variant`, default the campaign's first). Throws InputError for a file
/// that is not a valid, unedited campaign file (its stored texts must hash to its hash attribute), a
/// run outside the campaign or without a row in the file, or an unknown variant.
ReplayResult replay_run(const std::string& file, long k, const std::optional<std::string>& variant);

}  // namespace ftcmc::campaign
