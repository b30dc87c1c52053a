#pragma once
// What falsify and rare share: the search's own campaign (design = points, one variant, the search's
// options in its text), the box it searches, and an evaluator that flies points on the threads,
// journals every evaluation and, after a kill, answers the evaluations the journal already holds
// without flying them again. A search is deterministic given its seed, so a resumed search asks for
// the same points with the same ids, and picks up exactly where the journal ends.
#include <cstdint>
#include <unordered_map>
#include <string>
#include <utility>
#include <vector>

#include "model/plant_batch.h"
#include "store/record.h"
#include "run/session.h"
#include "campaign/spec.h"
#include "run/progress.h"
#include "search/search_options.h"
#include "model/aircraft_file.h"

namespace ftcmc::search {

/// The search's campaign: the user's campaign `base` (its dispersions, scenario, failure criteria and
/// output options) as design = points, for one variant, with the search's options as search.* keys,
/// and runs = the evaluation budget. An option "seed" is also the campaign seed (of the noise).
/// Throws InputError for a variant the campaign does not fly or a campaign without dispersions.
campaign::CampaignSpec search_campaign(const campaign::CampaignSpec& base, const std::string& variant, const std::string& search,
                                       const std::vector<std::pair<std::string, std::string>>& options, long budget,
                                       model::SourceCache* cache);

/// One dimension of the box a search explores, in design coordinates u.
struct BoxDimension {
  std::string key;
  bool categorical = false;   ///< a choice key: u in [0, 1) picks one of `categories` cells, as wide as their weights
  int categories = 0;
  double lower = 0, upper = 0;  ///< u range: [0, 1) for a bounded support, the 1e-6 .. 1 - 1e-6 quantiles for an unbounded one
  bool fixed = false;         ///< const(v): nothing to search
};
std::vector<BoxDimension> search_box(const campaign::CampaignSpec& c);
/// The largest double below 1: the top of a design coordinate's range.
constexpr double kUnitTop = 1.0 - 1.1102230246251565e-16;

/// The margin a search steers by: a /runs metric, safety_margin by default. Throws InputError
/// (naming --margin) for a name that is not safety_margin or margin_<criterion>.
int margin_index(const std::string& name);

struct EvaluatorOptions {
  campaign::SessionOptions session;
  int threads = 0;  ///< 0 = number of cores
  int margin = 0;   ///< metric index (margin_index)
  model::SimdIsa simd = model::best_simd_isa();  ///< a batch's evaluations fly in these lanes (the same bits)
};

/// The evaluator's options for a search writing `tool`'s file over `budget` evaluations.
EvaluatorOptions evaluator_options(const SearchCommon& o, const char* tool, long budget, int margin);

class Evaluator {
 public:
  Evaluator(const campaign::CampaignSpec& c, const EvaluatorOptions& o);
  ~Evaluator();
  Evaluator(const Evaluator&) = delete;
  Evaluator& operator=(const Evaluator&) = delete;

  bool already_complete() const { return session_.already_complete(); }

  /// Flies the points u[i] as evaluations first_id + i (noise and gusts from (seed, id)), on the
  /// threads; an evaluation the journal already holds (a resume) is taken from it after checking it
  /// is the same point. Returns the records (extra columns: the coordinates, the rest 0).
  std::vector<campaign::RunRecord> fly(std::uint64_t first_id, const std::vector<std::vector<double>>& u);
  /// The margin of a record: NaN for a scenario that was not flown (invalid_input).
  double margin(const campaign::RunRecord& r) const;
  /// Journals the records (with their extra columns now complete) that are not in the journal yet,
  /// and flushes it: after this, a kill loses none of them.
  void record(const std::vector<campaign::RunRecord>& rs);

  /// Evaluations flown in this process and taken from the journal.
  long flown() const { return flown_; }
  long reused() const { return reused_; }

  /// Writes the output for evaluations [0, n) with the search's groups; removes the journal.
  campaign::AssemblyReport finish(long n, const std::function<void(io::H5Writer&)>& add);

 private:
  const campaign::CampaignSpec& c_;
  EvaluatorOptions o_;
  campaign::OutputSession session_;
  std::unordered_map<std::uint64_t, campaign::RunRecord> journaled_;  // by id: the journal's at the start, not yet reused
  std::vector<bool> written_;                                         // by id (one bit each): in the journal
  std::uint64_t budget_ = 0;
  long flown_ = 0, reused_ = 0;
};

/// The shared progress line (run/progress.h).
using campaign::Progress;

}  // namespace ftcmc::search
