#pragma once
// A campaign: the base scenario, the design over the dispersed keys, the paired controller variants,
// the failure criteria and what to keep.
#include "io/chunk_codec.h"
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "campaign/design.h"
#include "campaign/distributions.h"
#include "sim/closed_loop.h"

namespace ftcmc::campaign {

class CampaignModel;

/// Run indices fit the journal's 32-bit fields, with room: 10^8 runs is weeks of a large cluster.
constexpr long kMaxRuns = 100000000;
/// A run's retained history travels through the journal and the writer's queue in memory (float32):
/// 64 MiB is 5.5 h of the 41 channels at 20 Hz.
constexpr std::size_t kMaxRunHistoryBytes = std::size_t{64} << 20;

struct Dispersion {
  std::string key;  ///< scenario key, e.g. faults.elevator.loe
  Distribution dist;
  std::string origin;  ///< the campaign file, or --set
  int line = 0;        ///< in origin
};

/// Which (run, variant) histories go to /timeseries: any that matches.
struct Retention {
  bool failures = true;
  bool all = false;
  long first = 0;  ///< runs 0 .. first-1
  long every = 0;  ///< runs divisible by every
  bool keep(long run, bool failed) const { return (failures && failed) || may_keep_whatever_happens(run); }
  /// Whether the run's history may be kept: before its status is known, only a failure can add it.
  bool may_keep(long run) const { return failures || may_keep_whatever_happens(run); }
  bool may_keep_whatever_happens(long run) const { return all || run < first || (every > 0 && run % every == 0); }
  bool any() const { return all || failures || first > 0 || every > 0; }
};

struct OutputOptions {
  Retention retention;
  double log_rate_hz = 20;  ///< stored histories: an overview; replay gives any run at the full rate
  int compression = io::kSzip;  ///< the histories' codec: io::kSzip, or a deflate level 0..9 with shuffle (io/chunk_codec.h)
  std::uint32_t history_width = 0;  ///< samples of a stored history row: the longest run's (set by read_campaign)
};

/// A scenario key set for a run, with where it was written (campaign file and line, or --set), so
/// that a scenario's refusal of it points there.
struct ScenarioOverride {
  std::string key, value, origin;
  int line = 0;
};

/// A column a search adds to /runs beside the campaign's (its points' coordinates, level, chain).
struct ExtraColumn {
  std::string name, units, long_name;
  bool integer = false;
};

struct CampaignSpec {
  std::string path, text;                   ///< the campaign file and its text (with --set lines as comments)
  std::string effective_text;               ///< the campaign as run, overrides applied (parseable)
  std::string scenario_path, scenario_text;
  std::vector<ScenarioOverride> scenario_overrides;  ///< failure.* and --set scenario keys
  long runs = 0;         ///< run indices; for a Saltelli design N (d + 2)
  long base_points = 0;  ///< Saltelli: N, the campaign file's runs
  std::uint64_t seed = 0;
  Design design = Design::MonteCarlo;
  std::vector<std::string> variants;  ///< registered controller names
  std::vector<Dispersion> dispersions;
  OutputOptions output;
  /// Design::Points (a search's file): the search ("falsify", "subset", "ce" or "is"), its options as written
  /// (search.* keys of the campaign text, so they are hashed and stored), and its /runs columns:
  /// u(<key>) for each dispersed key (the design coordinate in [0, 1) the row flew), then the
  /// search's own.
  std::string search;
  std::vector<std::pair<std::string, std::string>> search_options;
  std::vector<ExtraColumn> extra_columns;
  /// Per dispersion: {m, w} when it is a parameter of a fault whose mode is dispersion m, acting only
  /// where m draws its choice w (w = -1: a mode the choice never draws); {-1, -1}: always acts. A
  /// parameter that does not act in a run is NaN in its row.
  std::vector<std::pair<int, int>> active_under;
  /// The campaign compiled once (campaign/model.h): what every run's scenario is made from.
  std::shared_ptr<const CampaignModel> model;
};

/// The name of the /runs column of key's design coordinate in a points design.
inline std::string coordinate_column(const std::string& key) { return "u(" + key + ")"; }

/// The /runs columns of a search's file: u(<key>) per dispersion, then the search's own
/// ("subset": level, chain, step, accepted; "ce" and "is": stage, final, log_weight, weight; "falsify": phase,
/// restart).
std::vector<ExtraColumn> search_columns(const std::string& search, const std::vector<Dispersion>& dispersions);

/// The index the random streams (sensor noise, gusts) of run k derive from: k, or for a Saltelli
/// design its base point, so that the rows A_k, B_k and AB_k^(i) fly the same noise and differ only
/// in the dispersed inputs (the noise is then a factor that is never swapped).
inline std::uint64_t stream_index(const CampaignSpec& c, std::uint64_t run) {
  return c.design == Design::Saltelli ? run / saltelli_rows(c.dispersions.size()) : run;
}

/// The scenario overrides of run k: each dispersed key at its design coordinate, in the key's units.
std::vector<ScenarioOverride> run_overrides(const CampaignSpec& c, const std::vector<double>& u);

}  // namespace ftcmc::campaign
