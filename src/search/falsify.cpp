#include "search/falsify.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <thread>

#include "campaign/design.h"
#include "run/runner.h"
#include "search/evaluator.h"
#include "solvers/nlopt_minimize.h"
#include "util/error.h"
#include "util/json.h"
#include "util/rng.h"

namespace ftcmc::search {

namespace {
struct MethodName {
  FalsifyMethod m;
  const char* name;
};
constexpr MethodName kMethods[] = {{FalsifyMethod::LhsCobyla, "lhs-cobyla"}, {FalsifyMethod::LhsBobyqa, "lhs-bobyqa"},
                                   {FalsifyMethod::LhsSbplx, "lhs-sbplx"},   {FalsifyMethod::Crs2, "crs2"},
                                   {FalsifyMethod::DirectL, "direct-l"},     {FalsifyMethod::Isres, "isres"},
                                   {FalsifyMethod::Random, "random"}};

// A margin NLopt can compare: a scenario that was not flown (NaN) is as far from failing as it gets.
constexpr double kNotFlownMargin = 10;
}  // namespace

FalsifyMethod parse_falsify_method(const std::string& s) {
  std::string all;
  for (const auto& m : kMethods) {
    if (s == m.name) return m.m;
    all += (all.empty() ? "" : ", ") + std::string(m.name);
  }
  throw std::invalid_argument("'" + s + "' is not one of: " + all);
}

const char* falsify_method_name(FalsifyMethod m) {
  for (const auto& x : kMethods)
    if (x.m == m) return x.name;
  return "?";
}

std::vector<FalsifyMethod> all_falsify_methods() {
  std::vector<FalsifyMethod> v;
  for (const auto& m : kMethods) v.push_back(m.m);
  return v;
}

FalsifyResult falsify(const campaign::CampaignSpec& base, const FalsifyOptions& o, model::SourceCache& cache) {
  const auto wall0 = std::chrono::steady_clock::now();
  if (o.budget < 1 || o.budget > 1000000) throw InputError("", 0, "--budget", "must be a whole number in [1, 1000000]");
  const int margin = margin_index(o.margin);
  const std::size_t d = base.dispersions.size();
  const long start_points =
      o.start_points > 0 ? o.start_points : std::max(2L, std::min(static_cast<long>(2 * (d + 1)), std::max(2L, o.budget / 4)));
  const long local_budget = o.local_budget > 0 ? o.local_budget : 4 * static_cast<long>(d + 1);
  const std::vector<std::pair<std::string, std::string>> opts = {
      {"method", falsify_method_name(o.method)}, {"margin", o.margin},       {"budget", std::to_string(o.budget)},
      {"seed", std::to_string(o.seed)},          {"start_points", std::to_string(start_points)},
      {"local_budget", std::to_string(local_budget)}};
  const campaign::CampaignSpec c = search_campaign(base, o.variant, "falsify", opts, o.budget, &cache);
  const std::vector<BoxDimension> box = search_box(c);

  const EvaluatorOptions eo = evaluator_options(o, "falsify", o.budget, margin);
  // Signals are caught before the journal exists: a signal that finds the journal finds the handler.
  const campaign::StopSignals signals;
  Evaluator ev(c, eo);

  FalsifyResult res;
  res.method = falsify_method_name(o.method);
  res.variant = o.variant;
  res.margin = o.margin;
  res.out = o.out;
  for (const auto& b : box) {
    res.keys.push_back(b.key);
    res.words.emplace_back();
    for (const auto& d : c.dispersions)
      if (d.key == b.key && d.dist.kind == campaign::Distribution::Kind::Choice && !d.dist.numeric_choices) res.words.back() = d.dist.choices;
  }
  if (ev.already_complete()) {
    res.already_complete = true;
    return res;
  }
  Progress progress("falsify", o.quiet, o.budget, 0, /*eta=*/false);

  // Every evaluation goes through here, in id order: flown (or taken from the journal), journaled
  // with its phase and restart, and traced.
  std::vector<std::vector<double>> points;  // the u of each evaluation
  std::vector<campaign::RunRecord> best_rec(1);
  auto done = [&] { return res.falsified || campaign::stop_requested() || res.evaluations >= o.budget; };
  auto evaluate = [&](std::vector<std::vector<double>> us, int phase, int restart) {
    if (us.size() > static_cast<std::size_t>(o.budget - res.evaluations)) us.resize(static_cast<std::size_t>(o.budget - res.evaluations));
    std::vector<campaign::RunRecord> recs = ev.fly(static_cast<std::uint64_t>(res.evaluations), us);
    // The search ends at the first counterexample: a batch's points after it are dropped, so that the
    // file is the same for any thread count (a batch is as wide as the threads).
    for (std::size_t i = 0; i < recs.size(); ++i) {
      const double mi = ev.margin(recs[i]);
      if (!std::isnan(mi) && mi <= 0) {
        recs.resize(i + 1), us.resize(i + 1);
        break;
      }
    }
    std::vector<double> m(recs.size());
    for (std::size_t i = 0; i < recs.size(); ++i) {
      recs[i].extra[d] = phase;
      recs[i].extra[d + 1] = restart;
      m[i] = ev.margin(recs[i]);
      res.trace.push_back(m[i]);
      if (!std::isnan(m[i]) && (res.best_run < 0 || m[i] < res.best_margin)) {
        res.best_run = res.evaluations + static_cast<long>(i);
        res.best_margin = m[i];
        best_rec[0] = recs[i];
      }
      if (!std::isnan(m[i]) && m[i] <= 0) res.falsified = true;
      points.push_back(us[i]);
    }
    ev.record(recs);
    res.evaluations += static_cast<long>(recs.size());
    char what[64];
    std::snprintf(what, sizeof what, "best margin %.4g", res.best_run < 0 ? std::nan("") : res.best_margin);
    progress.update(res.evaluations, what);
    return m;
  };
  auto to_box = [&](const std::vector<double>& unit) {
    std::vector<double> u(d);
    for (std::size_t j = 0; j < d; ++j) u[j] = box[j].fixed ? box[j].lower : box[j].lower + unit[j] * (box[j].upper - box[j].lower);
    return u;
  };
  const int threads_batch = campaign::worker_threads(o.threads);

  // Uniform draws for the rest of the budget, in batches of the thread count (the draws do not depend
  // on the batching): random search, and what the lhs-* methods go on with when no key is continuous.
  auto random_search = [&](std::uint64_t stream_offset) {
    const campaign::DesignSampler mc(campaign::Design::MonteCarlo, o.seed + stream_offset, d, static_cast<std::size_t>(o.budget));
    while (!done()) {
      std::vector<std::vector<double>> us;
      for (int i = 0; i < threads_batch; ++i) us.push_back(to_box(mc.point(static_cast<std::uint64_t>(res.evaluations + i))));
      evaluate(us, 0, -1);
    }
  };
  if (o.method == FalsifyMethod::Random) {
    random_search(0);
  } else if (o.method == FalsifyMethod::Crs2 || o.method == FalsifyMethod::DirectL || o.method == FalsifyMethod::Isres) {
    // Global methods over the whole box; a choice key is searched as its coordinate (one cell per category).
    std::vector<std::size_t> free;
    for (std::size_t j = 0; j < d; ++j)
      if (!box[j].fixed) free.push_back(j);
    std::vector<double> lo, hi, x0;
    for (auto j : free) lo.push_back(box[j].lower), hi.push_back(box[j].upper), x0.push_back(0.5 * (box[j].lower + box[j].upper));
    solvers::SearchOptions so;
    so.method = o.method == FalsifyMethod::Crs2 ? solvers::SearchMethod::Crs2
                : o.method == FalsifyMethod::DirectL ? solvers::SearchMethod::DirectL : solvers::SearchMethod::Isres;
    so.max_evals = static_cast<int>(o.budget);
    so.seed = static_cast<unsigned>(o.seed & 0xffffffffu);
    so.stop = [&] { return done(); };
    const std::function<double(const std::vector<double>&)> f = [&](const std::vector<double>& x) {
      if (done()) return kNotFlownMargin;
      std::vector<double> u = to_box(std::vector<double>(d, 0.5));
      for (std::size_t i = 0; i < free.size(); ++i) u[free[i]] = std::clamp(x[i], box[free[i]].lower, box[free[i]].upper);
      const double m = evaluate({u}, 1, 0)[0];
      return std::isnan(m) ? kNotFlownMargin : m;
    };
    if (!free.empty()) solvers::minimize_search(f, x0, lo, hi, so);
  } else {
    // A space-filling start batch (LHS) on the threads, then a local method from its best points in
    // turn, each with the choice keys held at its start point's category; when the start points are
    // used up, from fresh uniform points.
    const campaign::DesignSampler lhs(campaign::Design::Lhs, o.seed, d, static_cast<std::size_t>(start_points));
    std::vector<std::vector<double>> starts;
    for (long k = 0; k < start_points; ++k) starts.push_back(to_box(lhs.point(static_cast<std::uint64_t>(k))));
    const std::vector<double> m0 = evaluate(starts, 0, -1);
    std::vector<std::size_t> order(m0.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const double x = std::isnan(m0[a]) ? kNotFlownMargin : m0[a], y = std::isnan(m0[b]) ? kNotFlownMargin : m0[b];
      return x < y;
    });
    std::vector<std::size_t> free;
    for (std::size_t j = 0; j < d; ++j)
      if (!box[j].fixed && !box[j].categorical) free.push_back(j);
    solvers::SearchOptions so;
    so.method = o.method == FalsifyMethod::LhsCobyla ? solvers::SearchMethod::Cobyla
                : o.method == FalsifyMethod::LhsBobyqa ? solvers::SearchMethod::Bobyqa : solvers::SearchMethod::Sbplx;
    so.stop = [&] { return done(); };
    so.initial_step = 0.25;
    so.xtol_rel = 1e-3;
    if (free.empty()) random_search(1);  // only choice and const keys: nothing for a local method to move
    for (int restart = 0; !done() && !free.empty(); ++restart) {
      const long before = res.evaluations;
      std::vector<double> start;
      if (static_cast<std::size_t>(restart) < order.size()) {
        start = starts[order[static_cast<std::size_t>(restart)]];
      } else {
        Rng rng(o.seed, static_cast<std::uint64_t>(restart), "falsify-restart");
        std::vector<double> unit(d);
        for (auto& v : unit) v = rng.uniform();
        start = to_box(unit);
      }
      std::vector<double> lo, hi, x0;
      for (auto j : free) lo.push_back(box[j].lower), hi.push_back(box[j].upper), x0.push_back(start[j]);
      // A local run that stalls above 0 hands over to the next start: each gets at most
      // local_budget simulations, and converges at a relative step of 1e-3.
      so.max_evals = static_cast<int>(std::min(o.budget - res.evaluations, local_budget));
      so.seed = static_cast<unsigned>((o.seed + static_cast<std::uint64_t>(restart)) & 0xffffffffu);
      const std::function<double(const std::vector<double>&)> f = [&](const std::vector<double>& x) {
        if (done()) return kNotFlownMargin;
        std::vector<double> u = start;
        for (std::size_t i = 0; i < free.size(); ++i) u[free[i]] = std::clamp(x[i], box[free[i]].lower, box[free[i]].upper);
        const double m = evaluate({u}, 1, restart)[0];
        return std::isnan(m) ? kNotFlownMargin : m;
      };
      solvers::minimize_search(f, x0, lo, hi, so);
      if (res.evaluations == before && !done()) throw std::logic_error("falsify: a local run made no evaluation");
    }
  }
  progress.finish();
  res.flown = ev.flown();
  res.interrupted = campaign::stop_requested() && !res.falsified && res.evaluations < o.budget;
  if (res.best_run >= 0) {
    res.best_u = points[static_cast<std::size_t>(res.best_run)];
    res.best_values = best_rec[0].inputs;
    res.best_status = sim::status_name(static_cast<sim::RunStatus>(best_rec[0].status));
    res.best_reason = best_rec[0].reason;
  }
  if (res.interrupted) return res;

  ev.finish(res.evaluations, [&](io::H5Writer& w) {
    w.group("/falsify");
    w.attribute("/falsify", "method", res.method);
    w.attribute("/falsify", "variant", res.variant);
    w.attribute("/falsify", "margin", res.margin);
    w.attribute("/falsify", "budget", static_cast<std::int64_t>(o.budget));
    w.attribute("/falsify", "seed", static_cast<std::int64_t>(o.seed));
    w.attribute("/falsify", "start_points", static_cast<std::int64_t>(start_points));
    w.attribute("/falsify", "falsified", static_cast<std::int64_t>(res.falsified ? 1 : 0));
    w.attribute("/falsify", "evaluations", static_cast<std::int64_t>(res.evaluations));
    w.attribute("/falsify", "best_run", static_cast<std::int64_t>(res.best_run));
    w.attribute("/falsify", "best_margin", res.best_run >= 0 ? res.best_margin : std::nan(""));
    w.dataset("/falsify/trace_margin", res.trace, "1", "margin of each evaluation in order (= /runs/<margin>; NaN: not flown)");
    std::vector<double> best_so_far;
    double b = std::numeric_limits<double>::infinity();
    for (double m : res.trace) best_so_far.push_back(b = std::isnan(m) ? b : std::min(b, m));
    w.dataset("/falsify/trace_best", best_so_far, "1", "smallest margin found up to each evaluation");
    w.dataset_strings("/falsify/keys", res.keys, "dispersed keys, the order of best_u and best_value");
    if (res.best_run >= 0) {
      w.dataset("/falsify/best_u", res.best_u, "1", "design coordinates of the worst case");
      w.dataset("/falsify/best_value", res.best_values, "", "inputs of the worst case as applied (units: /runs/<key>)");
    }
  });
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

namespace {
// A word choice's value as its word ("stuck"), else empty.
std::string word_of(const FalsifyResult& r, std::size_t i) {
  if (i >= r.words.size() || r.words[i].empty()) return "";
  const double v = r.best_values[i];
  if (!(v >= 0 && v < static_cast<double>(r.words[i].size()) && v == std::floor(v))) return "";
  return r.words[i][static_cast<std::size_t>(v)];
}
}  // namespace

std::string format_falsify(const FalsifyResult& r, bool json) {
  if (json) {
    JsonObject j;
    const double best = r.best_run >= 0 ? r.best_margin : std::nan("");  // null: no run had a margin
    j.boolean("falsified", r.falsified).num("simulations", static_cast<double>(r.evaluations)).num("best_margin", best);
    j.num("best_run", static_cast<double>(r.best_run)).str("best_status", r.best_status).str("variant", r.variant);
    j.str("method", r.method).str("margin", r.margin).str("file", r.out);
    JsonObject inputs;
    for (std::size_t i = 0; i < r.best_values.size() && i < r.keys.size(); ++i) {
      const std::string w = word_of(r, i);
      if (w.empty()) inputs.num(r.keys[i], r.best_values[i]);
      else inputs.str(r.keys[i], w);
    }
    j.object("best_inputs", inputs);
    if (r.best_run >= 0)
      j.str("replay", "ftcmc replay " + r.out + " --run " + std::to_string(r.best_run) + " --variant " + r.variant + " --out worst.h5");
    return j.str() + "\n";
  }
  char line[512];
  std::string s;
  if (r.best_run < 0) {
    std::snprintf(line, sizeof line, "%s: not falsified for %s after %ld simulations (%s); no run had a %s (none was flown)\n",
                  r.out.c_str(), r.variant.c_str(), r.evaluations, r.method.c_str(), r.margin.c_str());
    return line;
  }
  std::snprintf(line, sizeof line, "%s: %s for %s after %ld simulations (%s); smallest %s %.6g at run %ld (%s%s%s)\n", r.out.c_str(),
                r.falsified ? "FALSIFIED" : "not falsified", r.variant.c_str(), r.evaluations, r.method.c_str(), r.margin.c_str(),
                r.best_margin, r.best_run, r.best_status.c_str(), r.best_reason.empty() ? "" : ": ", r.best_reason.c_str());
  s += line;
  for (std::size_t i = 0; i < r.best_values.size() && i < r.keys.size(); ++i) {
    const std::string w = word_of(r, i);
    if (w.empty()) std::snprintf(line, sizeof line, "  %-30s %.6g\n", r.keys[i].c_str(), r.best_values[i]);
    else std::snprintf(line, sizeof line, "  %-30s %s\n", r.keys[i].c_str(), w.c_str());
    s += line;
  }
  s += "replay the worst case: ftcmc replay " + r.out + " --run " + std::to_string(r.best_run) + " --variant " + r.variant + " --out worst.h5\n";
  return s;
}

}  // namespace ftcmc::search
