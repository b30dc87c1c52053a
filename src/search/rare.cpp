#include "search/rare.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "campaign/distributions.h"
#include "io/hdf5_file.h"
#include "search/cross_entropy.h"
#include "search/design_point.h"
#include "search/evaluator.h"
#include "util/error.h"
#include "util/json.h"

namespace ftcmc::search {

namespace {
struct Interrupted {};

const char* stop_name(Stop s) {
  switch (s) {
    case Stop::converged: return "converged";
    case Stop::max_levels: return "max_levels";
    case Stop::budget: return "budget";
  }
  return "?";
}

// A search's batches: each is flown (or taken from the journal) and held until the algorithm has
// labelled its rows (a subset level's chain, step and acceptance; a cross-entropy stage's weights),
// then journaled. The smallest margin is kept as the worst case.
class Batches {
 public:
  Batches(Evaluator& ev, std::size_t d, RareResult& res) : ev_(ev), d_(d), res_(res) {}
  BatchEval eval() {
    return [this](const std::vector<Point>& points, std::vector<double>& g) {
      if (campaign::stop_requested()) throw Interrupted{};
      std::vector<std::vector<double>> us(points.size(), std::vector<double>(d_));
      for (std::size_t i = 0; i < points.size(); ++i)
        for (std::size_t k = 0; k < d_; ++k)
          us[i][k] = std::clamp(campaign::normal_cdf(points[i].z[k]), std::numeric_limits<double>::min(), kUnitTop);
      first_ = points.empty() ? 0 : points[0].eval_id;
      held_ = ev_.fly(first_, us);
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (points[i].eval_id != first_ + i) throw std::logic_error("rare: evaluation ids of a batch are not contiguous");
        g[i] = ev_.margin(held_[i]);  // NaN (not flown) never satisfies g <= b: it counts as safe
        if (!std::isnan(g[i]) && (res_.worst_run < 0 || g[i] < res_.worst_margin)) {
          res_.worst_run = static_cast<long>(points[i].eval_id);
          res_.worst_margin = g[i];
        }
      }
    };
  }
  /// The held row of evaluation id, for its labels.
  campaign::RunRecord& row(std::uint64_t id) { return held_.at(id - first_); }
  /// Journals the held batch once labelled.
  void record() {
    ev_.record(held_);
    done_ += held_.size();
  }
  long done() const { return static_cast<long>(done_); }

 private:
  Evaluator& ev_;
  std::size_t d_;
  RareResult& res_;
  std::vector<campaign::RunRecord> held_;
  std::uint64_t first_ = 0, done_ = 0;
};

// Runs the estimator; false if a signal interrupted it (the journal keeps what was flown).
template <class F>
bool fly_search(F&& estimate, Progress& progress, const Evaluator& ev, RareResult& res) {
  try {
    estimate();
  } catch (const Interrupted&) {
    res.interrupted = true;
  }
  progress.finish();
  res.flown = ev.flown();
  res.reused = ev.reused();
  return !res.interrupted;
}

// The checks both methods make of N, p0 and the levels (stages).
void check_levels(const RareOptions& o) {
  if (o.samples_per_level < 10 || o.samples_per_level > 1000000)
    throw InputError("", 0, "--samples-per-level", "must be a whole number in [10, 1000000]");
  if (!(o.p0 > 0 && o.p0 <= 0.5)) throw InputError("", 0, "--p0", "must lie in (0, 0.5]");
  if (o.max_levels < 1 || o.max_levels > 100) throw InputError("", 0, "--max-levels", "must be a whole number in [1, 100]");
}

// A number as the search's options text holds it: every bit, so the hash sees any change.
std::string exact_text(double x) {
  char t[32];
  std::snprintf(t, sizeof t, "%.17g", x);
  return t;
}

// What the result names before anything is flown: the variant, margin, method, file and options.
RareResult started(const RareOptions& o, const std::string& method) {
  RareResult res;
  res.cross_entropy = o.cross_entropy;
  res.variant = o.variant;
  res.margin = o.margin;
  res.method = method;
  res.out = o.out;
  res.samples_per_level = o.samples_per_level;
  res.p0 = o.p0;
  return res;
}

// Evaluations a run can need at most: level 0, then (N p0) chains of N/(N p0) - 1 new samples per level.
long evaluation_bound(const RareOptions& o) {
  const auto chains = static_cast<long>(std::lround(o.samples_per_level * o.p0));
  const long per_level = chains > 0 ? chains * (static_cast<long>(o.samples_per_level) / chains - 1) : 0;
  return static_cast<long>(o.samples_per_level) + static_cast<long>(o.max_levels - 1) * per_level;
}
}  // namespace

std::vector<std::vector<double>> failures_from_search_file(const std::string& file, const campaign::CampaignSpec& c,
                                                           const std::string& margin, int k) {
  const io::H5Reader f(file);
  const std::string kind = f.attribute_if("/", "design").value_or("");
  if (kind != "points" || !f.has("/runs/" + margin))
    throw InputError(file, 0, "--from", "is not a search's file (ftcmc falsify or rare) with the margin " + margin);
  const std::size_t n = f.length("/runs/" + margin);
  if (const auto keys = f.attribute_if("/", "dispersed_keys")) {
    // The same box: no key dispersed there that is not dispersed here (the loop below checks the converse).
    std::string here;
    for (const auto& d : c.dispersions) here += (here.empty() ? "" : ",") + d.key;
    std::size_t at = 0;
    while (at <= keys->size()) {
      const std::size_t end = std::min(keys->find(',', at), keys->size());
      const std::string k = keys->substr(at, end - at);
      if (!k.empty() && ("," + here + ",").find("," + k + ",") == std::string::npos)
        throw InputError(file, 0, k, "is dispersed there but not here: it must search the same box");
      at = end + 1;
    }
  }
  std::vector<std::vector<double>> u;
  for (const auto& d : c.dispersions) {
    const std::string col = "/runs/" + campaign::coordinate_column(d.key);
    if (!f.has(col) || !f.has("/runs/" + d.key))
      throw InputError(file, 0, d.key, "is dispersed here but not in that file: it must search the same box");
    const std::string want = "dispersed: " + d.dist.text + " (as applied)";
    const std::string got = f.attribute_if("/runs/" + d.key, "long_name").value_or("");
    if (got != want) throw InputError(file, 0, d.key, "is dispersed there as '" + got + "', here as '" + want + "': it must search the same box");
    u.push_back(f.doubles(col));
    if (u.back().size() != n) throw InputError(file, 0, col, "has another length than /runs/" + margin);
  }
  const std::vector<double> m = f.doubles("/runs/" + margin);
  // The failing rows nearest the origin of standard-normal space first: the likeliest failures,
  // not the deepest ones a falsification steers to.
  std::vector<std::vector<double>> z;
  std::vector<double> r2;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(m[i] <= 0)) continue;
    std::vector<double> zi(c.dispersions.size());
    double s = 0;
    for (std::size_t j = 0; j < zi.size(); ++j) {
      zi[j] = campaign::normal_quantile(std::clamp(u[j][i], std::numeric_limits<double>::min(), kUnitTop));
      s += zi[j] * zi[j];
    }
    z.push_back(std::move(zi));
    r2.push_back(s);
  }
  if (z.empty()) throw InputError(file, 0, "--from", "holds no failing row (" + margin + " <= 0): nothing to start from");
  std::vector<std::size_t> order(z.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return r2[a] < r2[b]; });
  // Distinct worst cases: a falsifier's last rows are steps of one local search, a unit apart or less.
  std::vector<std::vector<double>> out;
  for (std::size_t i : order) {
    if (static_cast<int>(out.size()) == k) break;
    bool near = false;
    for (const auto& y : out) {
      double s = 0;
      for (std::size_t j = 0; j < y.size(); ++j) s += (y[j] - z[i][j]) * (y[j] - z[i][j]);
      near = near || s < 1;
    }
    if (!near) out.push_back(z[i]);
  }
  return out;
}

namespace {
DesignPointOptions design_point_options(const RareOptions& o) {
  DesignPointOptions dp;
  dp.seed = o.seed;
  return dp;
}

RareResult rare_ce(const campaign::CampaignSpec& base, const RareOptions& o, model::SourceCache& cache) {
  const auto wall0 = std::chrono::steady_clock::now();
  check_levels(o);
  if (o.samples_per_level * o.p0 < 1) throw InputError("", 0, "--p0", "samples-per-level x p0 (a stage's elite) must be at least 1");
  const std::uint32_t final_samples = o.final_samples > 0 ? o.final_samples : o.samples_per_level;
  if (final_samples < 2 || final_samples > 1000000) throw InputError("", 0, "--final-samples", "must be a whole number in [2, 1000000]");
  if (o.components < 1 || o.components > 16) throw InputError("", 0, "--components", "must be a whole number in [1, 16]");
  const int margin = margin_index(o.margin);
  if (o.importance_only && o.from.empty()) throw InputError("", 0, "--method", "is needs --from FILE.h5 (a falsify or rare file of the same box)");
  const std::vector<std::vector<double>> starts =
      o.from.empty() ? std::vector<std::vector<double>>{} : failures_from_search_file(o.from, base, o.margin, o.components);
  const int stages = o.importance_only ? 0 : o.max_levels;
  const long start_bound = static_cast<long>(design_point_bound(starts.size(), base.dispersions.size(), design_point_options(o)));
  const long budget = static_cast<long>(stages) * o.samples_per_level + final_samples + start_bound;
  if (budget > 10000000)
    throw InputError("", 0, o.importance_only ? "--final-samples" : "--max-levels",
                     "samples-per-level x max-levels + final-samples (+ the design-point search of --from) allows over 1e7 simulations");
  const std::string method = o.importance_only ? "is" : "ce";
  std::vector<std::pair<std::string, std::string>> opts = {{"method", method},
                                                                 {"margin", o.margin},
                                                                 {"samples_per_stage", std::to_string(o.samples_per_level)},
                                                                 {"rho", exact_text(o.p0)},
                                                                 {"max_stages", std::to_string(o.max_levels)},
                                                                 {"final_samples", std::to_string(final_samples)},
                                                                 {"components", std::to_string(o.components)},
                                                                 {"seed", std::to_string(o.seed)}};
  // The starts are part of the search: the file's name and its points are hashed with it.
  if (!o.from.empty()) {
    std::string points;
    char num[32];
    for (const auto& z : starts) {
      points += points.empty() ? "" : "; ";
      for (std::size_t j = 0; j < z.size(); ++j) std::snprintf(num, sizeof num, "%s%.17g", j ? " " : "", z[j]), points += num;
    }
    opts.push_back({"from", o.from});
    opts.push_back({"from_points", points});
  }
  const campaign::CampaignSpec c = search_campaign(base, o.variant, method, opts, budget, &cache);
  const std::size_t d = c.dispersions.size();
  const EvaluatorOptions eo = evaluator_options(o, "rare", budget, margin);
  const campaign::StopSignals signals;  // before the journal exists, as for subset simulation
  Evaluator ev(c, eo);

  RareResult res = started(o, method);
  if (ev.already_complete()) {
    res.already_complete = true;
    return res;
  }
  // The bar: the design-point search at most, the stages a threshold usually takes here (three) and
  // the final sample.
  const long expected = std::min(budget, start_bound + std::min(stages, 3) * static_cast<long>(o.samples_per_level) + final_samples);
  Progress progress("rare", o.quiet, expected, 0, /*eta=*/true);
  progress.set_total(expected, true);
  Batches batches(ev, d, res);
  CeOptions co;
  co.samples_per_stage = o.samples_per_level;
  co.rho = o.p0;
  co.max_stages = stages;
  co.final_samples = final_samples;
  co.max_components = o.components;
  co.seed = o.seed;
  const auto on_samples = [&](const std::vector<CeSample>& rows) {
    for (const CeSample& x : rows) {
      campaign::RunRecord& r = batches.row(x.eval_id);
      r.extra[d] = x.stage;
      r.extra[d + 1] = x.final_sample ? 1 : 0;
      r.extra[d + 2] = x.log_weight;
      r.extra[d + 3] = std::exp(x.log_weight);
    }
    batches.record();
    // The bar: a stage whose elite all fail ends the adaptation, and only the final sample is left.
    std::size_t failing = 0;
    for (const CeSample& x : rows) failing += x.g <= 0;
    const bool last_stage = failing >= static_cast<std::size_t>(std::ceil(o.samples_per_level * o.p0 - 1e-9));
    if (!rows.empty() && rows[0].final_sample) progress.set_total(batches.done(), true);
    else if (!rows.empty())
      progress.set_total(std::min(budget, batches.done() + (last_stage ? 0L : static_cast<long>(o.samples_per_level)) + final_samples), true);
    char what[64];
    std::snprintf(what, sizeof what, "%s %u, worst margin %.4g", rows.empty() || !rows[0].final_sample ? "stage" : "final sample, after stage",
                  rows.empty() ? 0 : rows[0].stage, res.worst_run < 0 ? std::nan("") : res.worst_margin);
    progress.update(batches.done(), what);
  };
  // The design-point search's rows: stage -1, no weight (they are drawn from no density).
  const auto on_moves = [&](const std::vector<Point>& pts, const std::vector<double>&) {
    for (const Point& x : pts) {
      campaign::RunRecord& r = batches.row(x.eval_id);
      r.extra[d] = -1;
      r.extra[d + 1] = 0;
      r.extra[d + 2] = std::nan("");
      r.extra[d + 3] = std::nan("");
    }
    batches.record();
    progress.update(batches.done(), "moving --from's failures to the boundary");
  };
  const auto estimate = [&] {
    if (!starts.empty()) {
      res.starts = starts;
      const BatchEval eval = batches.eval();
      const DesignPoints dp = design_points(starts, eval, 0, design_point_options(o), on_moves);
      res.design_points = dp.points;
      res.design_point_evaluations = dp.evaluations;
      co.initial.mean = dp.points;
      co.initial.weight.assign(dp.points.size(), 1.0 / static_cast<double>(dp.points.size()));
      co.first_eval_id = dp.evaluations;
    }
    res.ce = cross_entropy(static_cast<std::uint32_t>(d), batches.eval(), co, on_samples);
  };
  if (!fly_search(estimate, progress, ev, res)) return res;
  const CeResult& e = res.ce;
  ev.finish(static_cast<long>(res.design_point_evaluations + e.evaluations), [&](io::H5Writer& w) {
    w.group("/rare");
    w.attribute("/rare", "method", method);
    if (!o.from.empty()) {
      w.attribute("/rare", "from", o.from);
      w.attribute("/rare", "design_point_evaluations", static_cast<std::int64_t>(res.design_point_evaluations));
      std::vector<double> a, b;
      for (const auto& z : res.starts) a.insert(a.end(), z.begin(), z.end());
      for (const auto& z : res.design_points) b.insert(b.end(), z.begin(), z.end());
      w.dataset_2d("/rare/from_points", a, res.starts.size(), d, "1",
                   "the --from file's failing rows the search started from, in standard-normal space (columns: dispersed_keys)");
      w.dataset_2d("/rare/design_points", b, res.design_points.size(), d, "1",
                   "those points moved to the failure boundary nearer the origin: the centres of the first density");
    }
    w.attribute("/rare", "variant", res.variant);
    w.attribute("/rare", "margin", res.margin);
    w.attribute("/rare", "pf", e.pf);
    w.attribute("/rare", "cov", e.cov);
    w.attribute("/rare", "ess", e.ess);
    w.attribute("/rare", "failures", static_cast<std::int64_t>(e.failures));
    w.attribute("/rare", "evaluations", static_cast<std::int64_t>(e.evaluations));
    w.attribute("/rare", "converged", static_cast<std::int64_t>(e.converged ? 1 : 0));
    w.attribute("/rare", "samples_per_stage", static_cast<std::int64_t>(o.samples_per_level));
    w.attribute("/rare", "rho", o.p0);
    w.attribute("/rare", "max_stages", static_cast<std::int64_t>(stages));  // is: 0, it flies no stage
    w.attribute("/rare", "final_samples", static_cast<std::int64_t>(final_samples));
    w.attribute("/rare", "max_components", static_cast<std::int64_t>(o.components));
    w.attribute("/rare", "seed", static_cast<std::int64_t>(o.seed));
    w.attribute("/rare", "worst_run", static_cast<std::int64_t>(res.worst_run));
    w.attribute("/rare", "worst_margin", res.worst_run >= 0 ? res.worst_margin : std::nan(""));
    std::vector<double> thr, ess, shift;
    std::vector<std::int64_t> elite, comps;
    for (const CeStage& st : e.stages) {
      thr.push_back(st.threshold), ess.push_back(st.elite_ess), shift.push_back(st.max_shift);
      elite.push_back(static_cast<std::int64_t>(st.elite)), comps.push_back(st.components);
    }
    w.dataset("/rare/threshold", thr, "1", "margin threshold of each stage: max(0, its (N rho)-th smallest margin)");
    w.dataset_int("/rare/elite", elite, "1", "samples of each stage with margin <= its threshold");
    w.dataset("/rare/elite_ess", ess, "1", "effective sample size of each stage's elite weights");
    w.dataset_int("/rare/components", comps, "1", "components of the density fitted at each stage");
    w.dataset("/rare/max_shift", shift, "1", "largest |mean| of that density in standard-normal space");
    std::vector<double> mean;
    for (const auto& mu : e.density.mean) mean.insert(mean.end(), mu.begin(), mu.end());
    w.dataset("/rare/density_weight", e.density.weight, "1", "weights of the final sample's mixture components");
    w.dataset_2d("/rare/density_mean", mean, e.density.mean.size(), d, "1",
                 "means of its unit-covariance components in standard-normal space (columns: dispersed_keys)");
  });
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}
}  // namespace

namespace {
// The passing samples (finite margin > 0) with the smallest margins, ties by evaluation id: where
// fresh noise is most likely to change an outcome. Kept as a sorted list of at most k.
class NearestPassing {
 public:
  explicit NearestPassing(std::size_t k) : k_(k) {}
  void offer(const Sample& x) {
    if (k_ == 0 || !(x.g > 0) || !std::isfinite(x.g)) return;
    const auto before = [](const Sample& a, const Sample& b) { return a.g < b.g || (a.g == b.g && a.eval_id < b.eval_id); };
    if (best_.size() == k_ && !before(x, best_.back())) return;
    best_.insert(std::upper_bound(best_.begin(), best_.end(), x, before), x);
    if (best_.size() > k_) best_.pop_back();
  }
  const std::vector<Sample>& points() const { return best_; }

 private:
  std::size_t k_;
  std::vector<Sample> best_;
};

// Flies each point `draws` times more as evaluations first_id, first_id + 1, ... (point-major), so
// each flight has its own noise and gusts of (seed, id), and labels the rows: level -1, chain = the
// run checked, step = the draw (1 .. draws). One batch: on the threads, journaled, resumable.
NoiseCheck noise_check(const std::vector<Sample>& points, std::uint32_t draws, std::uint64_t first_id, const BatchEval& eval,
                       Batches& batches, std::size_t d, Progress& progress) {
  NoiseCheck nc;
  nc.points = static_cast<std::uint32_t>(points.size());
  nc.draws = draws;
  if (points.empty()) return nc;
  std::vector<Point> batch;
  for (const Sample& x : points)
    for (std::uint32_t k = 0; k < draws; ++k) batch.push_back({x.z, first_id + batch.size()});
  progress.set_total(batches.done() + static_cast<long>(batch.size()), true);
  std::vector<double> g(batch.size());
  eval(batch, g);
  for (std::size_t i = 0; i < points.size(); ++i) {
    std::int64_t failed = 0;
    for (std::uint32_t k = 0; k < draws; ++k) {
      const std::size_t j = i * draws + k;
      campaign::RunRecord& r = batches.row(batch[j].eval_id);
      r.extra[d] = -1;
      r.extra[d + 1] = static_cast<double>(points[i].eval_id);
      r.extra[d + 2] = k + 1;
      r.extra[d + 3] = 0;
      failed += g[j] <= 0;
    }
    nc.runs.push_back(static_cast<std::int64_t>(points[i].eval_id));
    nc.failures.push_back(failed);
    nc.flipped += failed > 0;
  }
  batches.record();
  progress.update(batches.done(), "noise check");
  nc.share = static_cast<double>(nc.flipped) / nc.points;
  nc.cov_reliable = nc.share < kNoiseFlipShare;
  return nc;
}
}  // namespace

Method parse_rare_method(const std::string& s) {
  if (s == "acs") return Method::acs;
  if (s == "mma") return Method::mma;
  throw std::invalid_argument("'" + s + "' is not one of: acs, mma");
}

const char* rare_method_name(Method m) { return m == Method::acs ? "acs" : "mma"; }

RareResult rare(const campaign::CampaignSpec& base, const RareOptions& o, model::SourceCache& cache) {
  if (o.cross_entropy) return rare_ce(base, o, cache);
  const auto wall0 = std::chrono::steady_clock::now();
  check_levels(o);
  {
    // The geometry's own checks (N p0 seeds, N / (N p0) samples per chain, both whole), named for the user.
    const double seeds = o.samples_per_level * o.p0;
    const auto chains = static_cast<std::uint32_t>(std::lround(seeds));
    if (chains < 1 || std::abs(seeds - chains) > 1e-9 * seeds || o.samples_per_level % chains != 0 || chains == o.samples_per_level)
      throw InputError("", 0, "--p0",
                       "samples-per-level x p0 (the chains per level) must be a whole number that divides samples-per-level; got " +
                           std::to_string(seeds));
    // A level's CoV comes from the correlation along its chains, averaged over them: one chain
    // cannot estimate it (a CoV of NaN or 0 was reported), so fewer than 2 are refused.
    if (chains < 2)
      throw InputError("", 0, "--samples-per-level",
                       "samples-per-level x p0 = " + std::to_string(chains) +
                           " chain per level: the CoV needs at least 2 (e.g. --samples-per-level 20 with --p0 0.1)");
  }
  if (o.noise_check_points > 100000) throw InputError("", 0, "--noise-check", "must be a whole number in [0, 100000]");
  if (o.noise_draws < 1 || o.noise_draws > 1000) throw InputError("", 0, "--noise-draws", "must be a whole number in [1, 1000]");
  const int margin = margin_index(o.margin);
  const long check_evaluations = static_cast<long>(o.noise_check_points) * o.noise_draws;
  const long budget = evaluation_bound(o) + check_evaluations;
  if (budget > 10000000)
    throw InputError("", 0, check_evaluations > evaluation_bound(o) ? "--noise-check" : "--max-levels",
                     "the levels (samples-per-level x max-levels) and the noise check (noise-check x noise-draws) allow over 1e7 simulations");
  const std::vector<std::pair<std::string, std::string>> opts = {{"method", rare_method_name(o.method)},
                                                                 {"margin", o.margin},
                                                                 {"samples_per_level", std::to_string(o.samples_per_level)},
                                                                 {"p0", exact_text(o.p0)},
                                                                 {"max_levels", std::to_string(o.max_levels)},
                                                                 {"noise_check", std::to_string(o.noise_check_points)},
                                                                 {"noise_draws", std::to_string(o.noise_draws)},
                                                                 {"seed", std::to_string(o.seed)}};
  const campaign::CampaignSpec c = search_campaign(base, o.variant, "subset", opts, budget, &cache);
  const std::size_t d = c.dispersions.size();

  const EvaluatorOptions eo = evaluator_options(o, "rare", budget, margin);
  // Signals are caught before the journal exists: a signal that finds the journal finds the handler.
  const campaign::StopSignals signals;
  Evaluator ev(c, eo);

  RareResult res = started(o, rare_method_name(o.method));
  if (ev.already_complete()) {
    res.already_complete = true;
    return res;
  }
  // The bar's total is the expected count, not the bound.
  const long start_total = rare_expected_evaluations(State{}, o, budget);
  Progress progress("rare", o.quiet, start_total, 0, /*eta=*/true);
  progress.set_total(start_total, true);

  Batches batches(ev, d, res);
  const BatchEval eval = batches.eval();
  std::uint32_t level_now = 0;
  Hooks hooks;
  hooks.on_level = [&](const State& st) { progress.set_total(rare_expected_evaluations(st, o, budget), true); };
  NearestPassing nearest(o.noise_check_points);
  hooks.on_samples = [&](const std::vector<Sample>& rows) {
    for (const Sample& x : rows) nearest.offer(x);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      campaign::RunRecord& r = batches.row(rows[i].eval_id);
      r.extra[d] = rows[i].level;
      r.extra[d + 1] = rows[i].chain;
      r.extra[d + 2] = rows[i].step;
      r.extra[d + 3] = rows[i].accepted ? 1 : 0;
      level_now = rows[i].level;
    }
    batches.record();
    char what[64];
    std::snprintf(what, sizeof what, "level %u, worst margin %.4g", level_now, res.worst_run < 0 ? std::nan("") : res.worst_margin);
    progress.update(batches.done(), what);
  };

  Options so;
  so.samples_per_level = o.samples_per_level;
  so.p0 = o.p0;
  so.max_levels = o.max_levels;
  so.seed = o.seed;
  so.method = o.method;
  const auto estimate_and_check = [&] {
    res.estimate = subset_simulation(static_cast<std::uint32_t>(d), eval, so, hooks);
    res.noise = noise_check(nearest.points(), o.noise_draws, res.estimate.evaluations, eval, batches, d, progress);
  };
  if (!fly_search(estimate_and_check, progress, ev, res)) return res;

  const Result& e = res.estimate;
  const NoiseCheck& nc = res.noise;
  ev.finish(static_cast<long>(e.evaluations) + static_cast<long>(nc.points) * nc.draws, [&](io::H5Writer& w) {
    w.group("/rare");
    w.attribute("/rare", "method", res.method);
    w.attribute("/rare", "variant", res.variant);
    w.attribute("/rare", "margin", res.margin);
    w.attribute("/rare", "pf", e.pf);
    w.attribute("/rare", "cov", e.cov);
    w.attribute("/rare", "cov_upper", e.cov_upper);
    w.attribute("/rare", "evaluations", static_cast<std::int64_t>(e.evaluations));
    w.attribute("/rare", "stop", std::string(stop_name(e.stop)));
    w.attribute("/rare", "converged", static_cast<std::int64_t>(e.complete ? 1 : 0));
    w.attribute("/rare", "samples_per_level", static_cast<std::int64_t>(o.samples_per_level));
    w.attribute("/rare", "p0", o.p0);
    w.attribute("/rare", "max_levels", static_cast<std::int64_t>(o.max_levels));
    w.attribute("/rare", "seed", static_cast<std::int64_t>(o.seed));
    w.attribute("/rare", "worst_run", static_cast<std::int64_t>(res.worst_run));
    w.attribute("/rare", "worst_margin", res.worst_run >= 0 ? res.worst_margin : std::nan(""));
    std::vector<double> thr, cp, gam, cov, acc, scale;
    std::vector<std::int64_t> samples, failures, evals;
    for (const LevelStats& l : e.levels) {
      thr.push_back(l.threshold), cp.push_back(l.conditional_probability), gam.push_back(l.gamma), cov.push_back(l.cov);
      acc.push_back(l.acceptance_rate), scale.push_back(l.proposal_scale);
      samples.push_back(static_cast<std::int64_t>(l.samples)), failures.push_back(static_cast<std::int64_t>(l.failures));
      evals.push_back(static_cast<std::int64_t>(l.evaluations));
    }
    w.dataset("/rare/threshold", thr, "1", "margin threshold set from each level's samples (0 at the last level of a converged run)");
    w.dataset("/rare/conditional_probability", cp, "1", "fraction of each level's samples with margin <= its threshold");
    w.dataset("/rare/gamma", gam, "1", "chain correlation factor of each level (Au & Beck 2001 eq. 29; 0 at level 0)");
    w.dataset("/rare/level_cov", cov, "1", "CoV of each level's conditional probability");
    w.dataset("/rare/acceptance_rate", acc, "1", "accepted proposals / proposals of each level (1 at level 0)");
    w.dataset("/rare/proposal_scale", scale, "1", "acs: lambda at the start of the level; mma: the proposal SD");
    w.dataset_int("/rare/samples", samples, "1", "samples of each level (N)");
    w.dataset_int("/rare/failures", failures, "1", "samples of each level with margin <= its threshold");
    w.dataset_int("/rare/level_evaluations", evals, "1", "simulations flown at each level");
    w.attribute("/rare", "noise_check_points", static_cast<std::int64_t>(nc.points));
    w.attribute("/rare", "noise_draws", static_cast<std::int64_t>(nc.draws));
    w.attribute("/rare", "noise_check_evaluations", static_cast<std::int64_t>(nc.points) * nc.draws);
    w.attribute("/rare", "noise_flipped", static_cast<std::int64_t>(nc.flipped));
    w.attribute("/rare", "noise_flip_share", nc.points > 0 ? nc.share : std::nan(""));
    w.attribute("/rare", "cov_reliable", static_cast<std::int64_t>(nc.points == 0 ? -1 : nc.cov_reliable ? 1 : 0));  // -1: not checked
    w.dataset_int("/rare/noise_check_runs", nc.runs, "1", "the passing samples nearest the boundary (smallest margins), flown again under fresh noise");
    w.dataset_int("/rare/noise_check_failures", nc.failures, "1", "of each, the fresh noise draws that failed");
  });
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

long rare_expected_evaluations(const State& st, const RareOptions& o, long bound) {
  const long n = static_cast<long>(o.samples_per_level);
  const long per_level = n - static_cast<long>(std::llround(static_cast<double>(o.samples_per_level) * o.p0));
  const long flown = static_cast<long>(st.evaluations), levels = static_cast<long>(st.levels.size());
  if (st.converged) return flown;
  if (levels == 0) return std::min(bound, n + per_level);
  long left = 1;
  if (levels >= 2) {
    const double b = st.levels.back().threshold, step = st.levels[st.levels.size() - 2].threshold - b;
    const double ratio = b / step;
    left = step > 0 && std::isfinite(ratio) && ratio < 1e6 ? static_cast<long>(std::ceil(ratio)) : o.max_levels;
  }
  left = std::clamp(left, 1L, std::max(1L, static_cast<long>(o.max_levels) - levels));
  return std::min(bound, flown + left * per_level);
}

namespace {
// The worst case found and how to replay it (nothing if no run was flown).
std::string worst_line(const RareResult& r, const std::string& replay) {
  if (r.worst_run < 0) return "";
  char line[512];
  std::snprintf(line, sizeof line, "smallest %s %.6g at run %ld; replay it: %s\n", r.margin.c_str(), r.worst_margin, r.worst_run, replay.c_str());
  return line;
}

std::string format_ce(const RareResult& r, bool json, const std::string& replay) {
  const CeResult& e = r.ce;
  if (json) {
    JsonObject j;
    j.num("pf", e.pf).num("cov", e.cov).num("ess", e.ess).num("failures", static_cast<double>(e.failures));
    const double sims = static_cast<double>(e.evaluations + r.design_point_evaluations);
    j.num("simulations", sims).boolean("converged", e.converged).str("variant", r.variant).str("method", r.method);
    if (!r.starts.empty()) {
      std::vector<double> norms;
      for (const auto& z : r.design_points) norms.push_back(norm(z));
      j.num("design_point_evaluations", static_cast<double>(r.design_point_evaluations)).array("design_point_norms", norms);
    }
    j.str("margin", r.margin).num("samples_per_stage", r.samples_per_level).num("rho", r.p0).str("file", r.out);
    std::vector<double> thr, comps;
    for (const auto& st : e.stages) thr.push_back(st.threshold), comps.push_back(st.components);
    j.array("thresholds", thr).array("components", comps);
    if (r.worst_run >= 0) j.num("worst_run", static_cast<double>(r.worst_run)).num("worst_margin", r.worst_margin).str("replay", replay);
    return j.str() + "\n";
  }
  std::string s;
  char line[512], how[128];
  if (r.method == "is") std::snprintf(how, sizeof how, "importance sampling around --from's failures, %llu final samples",
                                      static_cast<unsigned long long>(e.evaluations));  // no stage: all of them final
  else std::snprintf(how, sizeof how, "cross-entropy IS, N = %u, rho = %g", r.samples_per_level, r.p0);
  std::snprintf(line, sizeof line,
                "%s: P(failure) for %s = %.4g, CoV %.3f (from the final sample's weights; effective sample size %.1f of %llu failing), "
                "%llu simulations (%s)\n",
                r.out.c_str(), r.variant.c_str(), e.pf, e.cov, e.ess, static_cast<unsigned long long>(e.failures),
                static_cast<unsigned long long>(e.evaluations + r.design_point_evaluations),
                how);
  s += line;
  if (!r.starts.empty()) {
    std::snprintf(line, sizeof line, "  %zu failures of the --from file moved to the boundary in %llu simulations; |z| from",
                  r.starts.size(), static_cast<unsigned long long>(r.design_point_evaluations));
    s += line;
    for (std::size_t i = 0; i < r.starts.size(); ++i) {
      std::snprintf(line, sizeof line, "%s %.2f to %.2f", i ? "," : "", norm(r.starts[i]), norm(r.design_points[i]));
      s += line;
    }
    s += "\n";
  }
  if (r.method == "is")
    s += "  importance sampling with unit Gaussians around those points, not adapted (--method ce adapts from them)\n";
  else if (!e.converged)
    s += "  no stage's threshold reached 0 (--max-levels): the estimate is unbiased, its CoV as stated; run again with a larger --max-levels and --force to adapt further\n";
  if (e.failures == 0) s += "  no final sample failed: the estimate is 0 and says only that p_f is small against 1 / final samples\n";
  s += "  stage  threshold   elite  elite ESS  components  max shift\n";
  for (std::size_t i = 0; i < e.stages.size(); ++i) {
    const auto& st = e.stages[i];
    std::snprintf(line, sizeof line, "  %5zu  %9.4g  %6llu  %9.1f  %10d  %9.3f\n", i, st.threshold, static_cast<unsigned long long>(st.elite),
                  st.elite_ess, st.components, st.max_shift);
    s += line;
  }
  return s + worst_line(r, replay);
}
}  // namespace

std::string format_rare(const RareResult& r, bool json) {
  const std::string replay =
      "ftcmc replay " + r.out + " --run " + std::to_string(r.worst_run) + " --variant " + r.variant + " --out worst.h5";
  if (r.cross_entropy) return format_ce(r, json, replay);
  const Result& e = r.estimate;
  if (json) {
    JsonObject j;
    const NoiseCheck& nc = r.noise;
    j.num("pf", e.pf).num("cov", e.cov).num("cov_upper", e.cov_upper);
    j.num("simulations", static_cast<double>(e.evaluations) + static_cast<double>(nc.points) * nc.draws);
    j.num("noise_check_points", nc.points).num("noise_draws", nc.draws).num("noise_flipped", nc.flipped);
    if (nc.points > 0) j.num("noise_flip_share", nc.share).boolean("cov_reliable", nc.cov_reliable);
    j.str("stop", stop_name(e.stop)).boolean("converged", e.complete).str("variant", r.variant).str("method", r.method);
    j.str("margin", r.margin).num("samples_per_level", r.samples_per_level).num("p0", r.p0).str("file", r.out);
    std::vector<double> thr, cp;
    for (const auto& l : e.levels) thr.push_back(l.threshold), cp.push_back(l.conditional_probability);
    j.array("thresholds", thr).array("conditional_probabilities", cp);
    if (r.worst_run >= 0) j.num("worst_run", static_cast<double>(r.worst_run)).num("worst_margin", r.worst_margin).str("replay", replay);
    return j.str() + "\n";
  }
  std::string s;
  char line[512];
  const char* what = e.complete ? "P(failure)" : "P(margin <= last threshold), an upper estimate only:";
  std::snprintf(line, sizeof line, "%s: %s for %s = %.4g, CoV %.3f (uncorrelated levels; %.3f if fully correlated), %llu simulations (%s, N = %u, p0 = %g)\n",
                r.out.c_str(), what, r.variant.c_str(), e.pf, e.cov, e.cov_upper, static_cast<unsigned long long>(e.evaluations),
                r.method.c_str(), r.samples_per_level, r.p0);
  s += line;
  if (!e.complete) {
    std::snprintf(line, sizeof line, "  stopped: %s (run again with a larger --max-levels and --force to go further)\n", stop_name(e.stop));
    s += line;
  }
  const NoiseCheck& nc = r.noise;
  if (nc.points > 0) {
    std::snprintf(line, sizeof line,
                  "  noise check: %u of the %u passing samples nearest the boundary failed under some of %u fresh noise draws "
                  "(%u more simulations)%s\n",
                  nc.flipped, nc.points, nc.draws, nc.points * nc.draws,
                  nc.cov_reliable ? "" : ": the noise decides outcomes there, and the stated CoV can understate the spread; "
                                         "take the fully correlated CoV as the error bar, or --method ce, whose error bar holds under noise");
    s += line;
  }
  s += "  level  threshold     P(level)   CoV     gamma   acceptance  simulations\n";
  for (std::size_t i = 0; i < e.levels.size(); ++i) {
    const auto& l = e.levels[i];
    std::snprintf(line, sizeof line, "  %5zu  %10.4g  %9.4g  %6.3f  %6.2f   %8.3f   %10llu\n", i, l.threshold, l.conditional_probability, l.cov,
                  l.gamma, l.acceptance_rate, static_cast<unsigned long long>(l.evaluations));
    s += line;
  }
  return s + worst_line(r, replay);
}

}  // namespace ftcmc::search
