#pragma once
// Falsification: the smallest margin of one variant over a campaign's dispersion box, searched until
// a run fails (margin <= 0: a counterexample) or the budget is spent. Every evaluation is a /runs row
// of a points-design file, so any of them replays.
#include <cstdint>
#include <string>
#include <vector>

#include "campaign/spec.h"
#include "model/aircraft_file.h"
#include "search/search_options.h"

namespace ftcmc::search {

enum class FalsifyMethod {
  LhsCobyla,  ///< a space-filling start batch on the threads, then COBYLA from its best points (restarts)
  LhsBobyqa,  ///< the same with BOBYQA
  LhsSbplx,   ///< the same with Subplex: the default (bench/README.md: the fewest simulations on the hard box)
  Crs2,       ///< NLopt's controlled random search over the whole box
  DirectL,    ///< NLopt's locally biased DIRECT
  Isres,      ///< NLopt's ISRES evolution strategy
  Random,     ///< uniform random search: the baseline
};
FalsifyMethod parse_falsify_method(const std::string& s);  ///< throws std::invalid_argument with the choices
const char* falsify_method_name(FalsifyMethod m);
std::vector<FalsifyMethod> all_falsify_methods();

struct FalsifyOptions : SearchCommon {
  FalsifyMethod method = FalsifyMethod::LhsSbplx;
  long budget = 200;
  int start_points = 0;  ///< of the start batch; 0 = 2 (d + 1) capped at a quarter of the budget
  long local_budget = 0; ///< lhs-*: simulations per local run before the next start; 0 = 4 (d + 1)
};

struct FalsifyResult {
  bool falsified = false;   ///< a run with margin <= 0 was found
  bool interrupted = false; ///< stopped by a signal: the journal holds the evaluations, resume continues
  bool already_complete = false;
  long evaluations = 0;     ///< simulations the search used (this process and any before a resume)
  long flown = 0;           ///< flown by this process
  long best_run = -1;       ///< the evaluation with the smallest margin
  double best_margin = 0;
  std::string best_status, best_reason;
  std::vector<std::string> keys;
  std::vector<std::vector<std::string>> words;  ///< per key: a word choice's items (a value is its index), else empty
  std::vector<double> best_u, best_values;
  std::vector<double> trace;  ///< margin of each evaluation, in order (NaN: not flown)
  std::string method, variant, margin, out;
  double wall_s = 0;
};

/// Runs the search and writes its file (out). Throws InputError for refused input (before anything
/// is written) and IoError when the output cannot be written.
FalsifyResult falsify(const campaign::CampaignSpec& base, const FalsifyOptions& o, model::SourceCache& cache);

/// A one-line summary, the replay command of the worst case, or JSON.
std::string format_falsify(const FalsifyResult& r, bool json);

}  // namespace ftcmc::search
