#include "search/rare.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "campaign/distributions.h"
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

// Evaluations a run can need at most: level 0, then (N p0) chains of N/(N p0) - 1 new samples per level.
long evaluation_bound(const RareOptions& o) {
  const auto chains = static_cast<long>(std::lround(o.samples_per_level * o.p0));
  const long per_level = chains > 0 ? chains * (static_cast<long>(o.samples_per_level) / chains - 1) : 0;
  return static_cast<long>(o.samples_per_level) + static_cast<long>(o.max_levels - 1) * per_level;
}
}  // namespace

Method parse_rare_method(const std::string& s) {
  if (s == "acs") return Method::acs;
  if (s == "mma") return Method::mma;
  throw std::invalid_argument("'" + s + "' is not one of: acs, mma");
}

const char* rare_method_name(Method m) { return m == Method::acs ? "acs" : "mma"; }

RareResult rare(const campaign::CampaignSpec& base, const RareOptions& o, model::SourceCache& cache) {
  const auto wall0 = std::chrono::steady_clock::now();
  if (o.samples_per_level < 10 || o.samples_per_level > 1000000)
    throw InputError("", 0, "--samples-per-level", "must be a whole number in [10, 1000000]");
  if (!(o.p0 > 0 && o.p0 <= 0.5)) throw InputError("", 0, "--p0", "must lie in (0, 0.5]");
  if (o.max_levels < 1 || o.max_levels > 100) throw InputError("", 0, "--max-levels", "must be a whole number in [1, 100]");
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
  const int margin = margin_index(o.margin);
  const long budget = evaluation_bound(o);
  if (budget > 10000000) throw InputError("", 0, "--max-levels", "samples-per-level x max-levels allows over 1e7 simulations");
  char p0_text[32];
  std::snprintf(p0_text, sizeof p0_text, "%.17g", o.p0);
  const std::vector<std::pair<std::string, std::string>> opts = {{"method", rare_method_name(o.method)},
                                                                 {"margin", o.margin},
                                                                 {"samples_per_level", std::to_string(o.samples_per_level)},
                                                                 {"p0", p0_text},
                                                                 {"max_levels", std::to_string(o.max_levels)},
                                                                 {"seed", std::to_string(o.seed)}};
  const campaign::CampaignSpec c = search_campaign(base, o.variant, "subset", opts, budget, &cache);
  const std::size_t d = c.dispersions.size();

  const EvaluatorOptions eo = evaluator_options(o, "rare", budget, margin);
  // Signals are caught before the journal exists: a signal that finds the journal finds the handler.
  const campaign::StopSignals signals;
  Evaluator ev(c, eo);

  RareResult res;
  res.variant = o.variant;
  res.margin = o.margin;
  res.method = rare_method_name(o.method);
  res.out = o.out;
  res.samples_per_level = o.samples_per_level;
  res.p0 = o.p0;
  if (ev.already_complete()) {
    res.already_complete = true;
    return res;
  }
  // The bar's total is the expected count, not the bound.
  const long start_total = rare_expected_evaluations(State{}, o, budget);
  Progress progress("rare", o.quiet, start_total, 0, /*eta=*/true);
  progress.set_total(start_total, true);

  // A batch is flown (or taken from the journal) and held until the algorithm has decided which of
  // its proposals the chains accept; then it is journaled with its level, chain, step and acceptance.
  std::vector<campaign::RunRecord> held;
  std::uint64_t held_first = 0;
  std::uint64_t done = 0;
  std::uint32_t level_now = 0;
  const BatchEval eval = [&](const std::vector<Point>& points, std::vector<double>& g) {
    if (campaign::stop_requested()) throw Interrupted{};
    std::vector<std::vector<double>> us(points.size(), std::vector<double>(d));
    for (std::size_t i = 0; i < points.size(); ++i)
      for (std::size_t k = 0; k < d; ++k)
        us[i][k] = std::clamp(campaign::normal_cdf(points[i].z[k]), std::numeric_limits<double>::min(), kUnitTop);
    held_first = points.empty() ? 0 : points[0].eval_id;
    held = ev.fly(held_first, us);
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (points[i].eval_id != held_first + i) throw std::logic_error("rare: evaluation ids of a batch are not contiguous");
      g[i] = ev.margin(held[i]);  // NaN (not flown) never satisfies g <= b: it counts as safe
      if (!std::isnan(g[i]) && (res.worst_run < 0 || g[i] < res.worst_margin)) {
        res.worst_run = static_cast<long>(points[i].eval_id);
        res.worst_margin = g[i];
      }
    }
  };
  Hooks hooks;
  hooks.on_level = [&](const State& st) { progress.set_total(rare_expected_evaluations(st, o, budget), true); };
  hooks.on_samples = [&](const std::vector<Sample>& rows) {
    for (std::size_t i = 0; i < rows.size(); ++i) {
      campaign::RunRecord& r = held.at(rows[i].eval_id - held_first);
      r.extra[d] = rows[i].level;
      r.extra[d + 1] = rows[i].chain;
      r.extra[d + 2] = rows[i].step;
      r.extra[d + 3] = rows[i].accepted ? 1 : 0;
      level_now = rows[i].level;
    }
    ev.record(held);
    done += rows.size();
    char what[64];
    std::snprintf(what, sizeof what, "level %u, worst margin %.4g", level_now, res.worst_run < 0 ? std::nan("") : res.worst_margin);
    progress.update(static_cast<long>(done), what);
  };

  Options so;
  so.samples_per_level = o.samples_per_level;
  so.p0 = o.p0;
  so.max_levels = o.max_levels;
  so.seed = o.seed;
  so.method = o.method;
  try {
    res.estimate = subset_simulation(static_cast<std::uint32_t>(d), eval, so, hooks);
  } catch (const Interrupted&) {
    progress.finish();
    res.interrupted = true;
    res.flown = ev.flown();
    res.reused = ev.reused();
    return res;
  }
  progress.finish();
  res.flown = ev.flown();
  res.reused = ev.reused();

  const Result& e = res.estimate;
  ev.finish(static_cast<long>(e.evaluations), [&](io::H5Writer& w) {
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

std::string format_rare(const RareResult& r, bool json) {
  const Result& e = r.estimate;
  const std::string replay =
      "ftcmc replay " + r.out + " --run " + std::to_string(r.worst_run) + " --variant " + r.variant + " --out worst.h5";
  if (json) {
    JsonObject j;
    j.num("pf", e.pf).num("cov", e.cov).num("cov_upper", e.cov_upper).num("simulations", static_cast<double>(e.evaluations));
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
  s += "  level  threshold     P(level)   CoV     gamma   acceptance  simulations\n";
  for (std::size_t i = 0; i < e.levels.size(); ++i) {
    const auto& l = e.levels[i];
    std::snprintf(line, sizeof line, "  %5zu  %10.4g  %9.4g  %6.3f  %6.2f   %8.3f   %10llu\n", i, l.threshold, l.conditional_probability, l.cov,
                  l.gamma, l.acceptance_rate, static_cast<unsigned long long>(l.evaluations));
    s += line;
  }
  if (r.worst_run >= 0) {
    std::snprintf(line, sizeof line, "smallest %s %.6g at run %ld; replay it: %s\n", r.margin.c_str(), r.worst_margin, r.worst_run, replay.c_str());
    s += line;
  }
  return s;
}

}  // namespace ftcmc::search
