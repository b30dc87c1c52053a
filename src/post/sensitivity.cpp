#include "post/sensitivity.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

#include "campaign/design.h"
#include "store/record.h"
#include "run/runner.h"
#include "store/summary.h"
#include "io/hdf5_file.h"
#include "io/ini.h"
#include "io/paths.h"
#include "sim/monitor.h"
#include "stats/sensitivity.h"
#include "util/error.h"
#include "util/json.h"
#include "store/layout.h"

namespace ftcmc::campaign {

namespace {

std::vector<std::string> split_list(const std::string& s) { return io::split_list(s); }

}  // namespace

SensitivityResult compute_sensitivity(const std::string& file, const SensitivityOptions& o) {
  const CampaignSummary summary = read_summary(file);  // every index, length and enum checked first
  const io::H5Reader f(file);
  SensitivityResult res;
  res.file = file;
  res.metric = o.metric;
  res.confidence = o.confidence;
  res.complete = summary.complete;
  res.rows = summary.rows;
  res.expected_rows = (summary.run_end - summary.run_begin) * static_cast<long>(summary.variants.size());
  if (summary.rows_of.of == SummaryRows::Of::Search)
    throw InputError(file, 0, "", "is the file of a search (" + summary.kind +
                                      "): its rows are the points the search chose to fly, not a sample of the dispersions, so no "
                                      "sensitivity index of them means anything; run a campaign of the same file (design = lhs, or saltelli)");
  if (o.bootstrap != 0 && o.bootstrap < kMinBootstrap)
    throw InputError("", 0, "--bootstrap", "give 0 (no intervals) or at least " + std::to_string(kMinBootstrap) +
                                               " resamples: a 95 % percentile interval of fewer lies on their extremes");
  if (o.permutations != 0 && o.permutations < kMinPermutations)
    throw InputError("", 0, "--permutations", "give 0 (no p-values) or at least " + std::to_string(kMinPermutations) +
                                                  " permutations: a p-value from P of them is at least 1 / (P + 1)");
  const std::string design = f.attribute("/", "design");
  res.method = o.method == "auto" ? (design == "saltelli" ? "sobol" : "hsic") : o.method;
  if (res.method != "sobol" && res.method != "hsic") throw InputError("", 0, "--method", "'" + escaped_excerpt(o.method) + "' is not one of: auto, sobol, hsic");
  if (res.method == "sobol" && design != "saltelli")
    throw InputError(file, 0, "--method", "Sobol' indices need a design = saltelli campaign (this one is " + design + "); use --method hsic");
  const bool failure = o.metric == "failure";
  if (!failure && sim::metric_index(o.metric) < 0) {
    if (o.metric_option == "--margin")
      throw InputError("", 0, "--margin", "'" + escaped_excerpt(o.metric) + "' is not a margin (" + sim::margin_names() + ")");
    throw InputError("", 0, o.metric_option, "'" + escaped_excerpt(o.metric) + "' is not a /runs metric nor 'failure'");
  }
  if (o.seed) {
    res.seed = *o.seed;
  } else {
    const auto s = io::parse_integer(f.attribute("/", "seed"));
    res.seed = s ? static_cast<std::uint64_t>(*s) : 1;
  }
  res.bootstrap = res.method == "sobol" ? o.bootstrap : 0;
  res.permutations = res.method == "hsic" ? o.permutations : 0;

  const std::vector<std::string> keys = split_list(f.attribute("/", "dispersed_keys"));
  if (keys.empty() || keys.front().empty()) throw InputError(file, 0, "", "the campaign disperses no key");
  const auto variant = f.ints(layout::kVariant), status = f.ints(layout::kStatus), run = f.ints(layout::kRun);
  if (!failure && metric_added_since(o.metric) && file_predates_added_metrics(f))
    throw InputError(file, 0, o.metric_option, "'" + o.metric + "' was not measured by the ftcmc build that wrote the file");
  const std::vector<double> y_metric = failure ? std::vector<double>() : f.doubles(layout::kRunsPrefix + o.metric);
  std::vector<std::vector<double>> x(keys.size());
  std::vector<bool> categorical(keys.size(), false);
  for (std::size_t j = 0; j < keys.size(); ++j) {
    x[j] = f.doubles(layout::kRunsPrefix + keys[j]);
    if (x[j].size() != run.size()) throw InputError(file, 0, "", layout::kRunsPrefix + keys[j] + " is of another length");
    // Choice keys (their long_name says the distribution) take the Kronecker kernel.
    categorical[j] = f.attribute_if(layout::kRunsPrefix + keys[j], "enum").has_value() ||
                     f.attribute(layout::kRunsPrefix + keys[j], "long_name").find("choice(") != std::string::npos;
    // A fault-mode parameter is NaN where its mode was not drawn: HSIC's kernel needs a value in
    // every row (Sobol' indices need only the outputs of the design).
    const auto inactive = static_cast<std::size_t>(std::count_if(x[j].begin(), x[j].end(), [](double v) { return std::isnan(v); }));
    if (res.method == "hsic" && inactive > 0)
      throw InputError(file, 0, "--method",
                       "hsic: " + keys[j] + " does not act in " + std::to_string(inactive) + " rows (NaN: a parameter of a fault mode they did "
                       "not draw); HSIC needs every key to act in every row: disperse the mode's parameters in a campaign of one mode, or use "
                       "a saltelli design and --method sobol");
  }
  const std::size_t n = run.size();
  const int invalid = static_cast<int>(sim::RunStatus::InvalidInput);
  // A row's value: the metric, or 1 for a failure and 0 for a flown run that passed; NaN without one.
  auto value = [&](std::size_t i) {
    if (status[i] == invalid) return std::numeric_limits<double>::quiet_NaN();
    if (failure) return sim::is_failure(static_cast<sim::RunStatus>(status[i])) ? 1.0 : 0.0;
    return y_metric[i];
  };

  for (std::size_t v = 0; v < summary.variants.size(); ++v) {
    const std::string& vname = summary.variants[v].variant;
    if (o.variant && *o.variant != vname) continue;
    VariantSensitivity vs;
    vs.variant = vname;
    std::vector<std::size_t> rows;
    for (std::size_t i = 0; i < n; ++i)
      if (variant[i] == static_cast<std::int64_t>(v)) rows.push_back(i);
    auto note_missing = [&](std::size_t i) { ++vs.left_out_by_status[sim::status_name(static_cast<sim::RunStatus>(status[i]))]; };
    if (res.method == "sobol") {
      const std::size_t d = keys.size(), per = saltelli_rows(d);
      const auto bp = io::parse_integer(f.attribute_if("/", "base_points").value_or("0"));
      const std::size_t N = bp ? static_cast<std::size_t>(*bp) : 0;
      // f by base point and block; a base point without all its d + 2 values is left out whole.
      std::vector<std::vector<double>> fk(N, std::vector<double>(per, std::numeric_limits<double>::quiet_NaN()));
      std::vector<bool> present(N * per, false);  // the runs with a row (a partial file lacks some)
      for (std::size_t i : rows) {
        const auto r = static_cast<std::size_t>(run[i]);
        if (r / per < N) fk[r / per][r % per] = value(i), present[r] = true;
      }
      stats::SaltelliOutputs out;
      out.fAB.resize(d);
      for (std::size_t k = 0; k < N; ++k) {
        if (!summary.complete) {
          // A partial file: rows of this base point may simply not be flown yet.
          bool absent = false;
          for (std::size_t b = 0; b < per && !absent; ++b) absent = !present[k * per + b];
          if (absent) {
            ++vs.not_in_file;
            continue;
          }
        }
        const bool whole = std::all_of(fk[k].begin(), fk[k].end(), [](double y) { return std::isfinite(y); });
        if (!whole) {
          ++vs.left_out;
          continue;
        }
        out.fA.push_back(fk[k][0]);
        out.fB.push_back(fk[k][1]);
        for (std::size_t i = 0; i < d; ++i) out.fAB[i].push_back(fk[k][2 + i]);
      }
      for (std::size_t i : rows)
        if (!std::isfinite(value(i))) note_missing(i);
      vs.used = static_cast<long>(out.fA.size());
      if (vs.used < 2) throw InputError(file, 0, "", "variant " + vname + ": fewer than 2 complete base points");
      const stats::SobolResult s = stats::sobol_indices(out, o.bootstrap, res.seed, o.confidence);
      vs.mean = s.mean;
      vs.variance = s.variance;
      vs.degenerate = s.degenerate;
      for (std::size_t j = 0; j < d; ++j) {
        KeySensitivity k;
        k.key = keys[j];
        k.categorical = categorical[j];
        const auto& si = s.indices[j];
        k.S = si.S, k.S_low = si.S_low, k.S_high = si.S_high, k.ST = si.ST, k.ST_low = si.ST_low, k.ST_high = si.ST_high;
        vs.keys.push_back(k);
      }
    } else {
      std::vector<double> y;
      std::vector<std::vector<double>> xs(keys.size());
      for (std::size_t i : rows) {
        const double yi = value(i);
        if (!std::isfinite(yi)) {
          note_missing(i);
          ++vs.left_out;
          continue;
        }
        y.push_back(yi);
        for (std::size_t j = 0; j < keys.size(); ++j) xs[j].push_back(x[j][i]);
      }
      vs.used = static_cast<long>(y.size());
      if (vs.used < 2) throw InputError(file, 0, "", "variant " + vname + ": fewer than 2 rows with a value");
      const double mean = std::accumulate(y.begin(), y.end(), 0.0) / static_cast<double>(y.size());
      double ss = 0;
      for (double yi : y) ss += (yi - mean) * (yi - mean);
      vs.mean = mean;
      vs.variance = ss / static_cast<double>(y.size());
      const auto ky = failure ? stats::KernelKind::Categorical : stats::KernelKind::Gaussian;
      for (std::size_t j = 0; j < keys.size(); ++j) {
        KeySensitivity k;
        k.key = keys[j];
        k.categorical = categorical[j];
        // One stream per key and variant: the p-values do not depend on which keys are asked for.
        const std::uint64_t s = res.seed ^ (0x9E3779B97F4A7C15ULL * (j + 1)) ^ (0xBF58476D1CE4E5B9ULL * (v + 1));
        const stats::HsicResult h = stats::hsic_index(xs[j], categorical[j] ? stats::KernelKind::Categorical : stats::KernelKind::Gaussian, y,
                                                      ky, o.permutations, s);
        k.r2 = h.r2;
        k.p_value = o.permutations > 0 ? h.p_value : std::numeric_limits<double>::quiet_NaN();  // none computed
        vs.keys.push_back(k);
      }
      vs.degenerate = !(vs.variance > 0);
    }
    res.variants.push_back(vs);
  }
  if (res.variants.empty()) throw InputError(file, 0, "--variant", "'" + escaped_excerpt(o.variant.value_or("")) + "' is not a variant of this campaign");
  return res;
}

void write_sensitivity(const SensitivityResult& r) {
  // The file the user named: a link's target, under the target's lock (no campaign resumes it while
  // it is rewritten), and the temporary copy beside the target, so that the rename replaces it.
  const std::string target = io::edit_target(r.file, "file");
  const io::FileLock lock(lock_path(target), r.file, "file");
  io::remove_stale_temporaries(target);
  io::H5Writer w(target, io::H5Writer::Edit{});
  const std::string g = "/sensitivity/" + r.method + "/" + r.metric;
  w.remove(g);
  w.group(g);
  std::vector<std::string> keys, variants;
  for (const auto& k : r.variants.front().keys) keys.push_back(k.key);
  for (const auto& v : r.variants) variants.push_back(v.variant);
  const std::size_t V = r.variants.size(), K = keys.size();
  w.dataset_strings(g + "/keys", keys, "dispersed keys, the column order of every table here");
  w.dataset_strings(g + "/variants", variants, "variants, the row order of every table here");
  auto table = [&](const char* name, auto get, const char* units, const std::string& long_name) {
    std::vector<double> t;
    for (const auto& v : r.variants)
      for (const auto& k : v.keys) t.push_back(get(k));
    w.dataset_2d(g + "/" + name, t, V, K, units, long_name);
  };
  std::vector<double> used, left, mean, var;
  for (const auto& v : r.variants) used.push_back(static_cast<double>(v.used)), left.push_back(static_cast<double>(v.left_out)),
                                   mean.push_back(v.mean), var.push_back(v.variance);
  if (r.method == "sobol") {
    table("S", [](const KeySensitivity& k) { return k.S; }, "1", "first-order index, Saltelli et al. 2010: mean f_B (f_AB - f_A) / V");
    table("S_low", [](const KeySensitivity& k) { return k.S_low; }, "1", "bootstrap percentile interval of S, lower end");
    table("S_high", [](const KeySensitivity& k) { return k.S_high; }, "1", "bootstrap percentile interval of S, upper end");
    table("ST", [](const KeySensitivity& k) { return k.ST; }, "1", "total index, Jansen 1999: mean (f_A - f_AB)^2 / (2 V)");
    table("ST_low", [](const KeySensitivity& k) { return k.ST_low; }, "1", "bootstrap percentile interval of ST, lower end");
    table("ST_high", [](const KeySensitivity& k) { return k.ST_high; }, "1", "bootstrap percentile interval of ST, upper end");
    w.dataset(g + "/base_points", used, "1", "complete base points used, per variant");
    w.dataset(g + "/base_points_left_out", left, "1", "base points left out (a row without a value), per variant");
  } else {
    table("r2", [](const KeySensitivity& k) { return k.r2; }, "1", "normalised R2-HSIC, Gaussian kernels (Kronecker for choice keys and the failure indicator), V-statistic");
    table("p_value", [](const KeySensitivity& k) { return k.p_value; }, "1", "permutation p-value of independence");
    w.dataset(g + "/rows", used, "1", "rows used, per variant");
    w.dataset(g + "/rows_left_out", left, "1", "rows without a value, per variant");
  }
  w.dataset(g + "/mean", mean, "1", "mean of the output over the rows used, per variant");
  w.dataset(g + "/variance", var, "1", "population variance of the output (Sobol': over the A and B rows), per variant");
  w.attribute(g, "metric", r.metric);
  w.attribute(g, "method", r.method);
  w.attribute(g, "seed", static_cast<std::int64_t>(r.seed));
  w.attribute(g, "confidence", r.confidence);
  w.attribute(g, "bootstrap", static_cast<std::int64_t>(r.bootstrap));
  w.attribute(g, "permutations", static_cast<std::int64_t>(r.permutations));
  // Of a partial file: the indices are of the rows flown so far, which a later resume changes.
  w.attribute(g, "complete", static_cast<std::int64_t>(r.complete ? 1 : 0));
  w.attribute(g, "rows", static_cast<std::int64_t>(r.rows));
  w.commit();
}

std::string format_sensitivity(const SensitivityResult& r, bool json) {
  const bool sobol = r.method == "sobol";
  if (json) {
    std::string vs;
    for (const auto& v : r.variants) {
      std::string ks;
      for (const auto& k : v.keys) {
        JsonObject j;
        j.str("key", k.key);
        if (sobol) j.num("S", k.S).array("S_ci", {k.S_low, k.S_high}).num("ST", k.ST).array("ST_ci", {k.ST_low, k.ST_high});
        else j.num("r2", k.r2).num("p_value", k.p_value);
        ks += (ks.empty() ? "" : ", ") + j.str();
      }
      JsonObject lo;
      for (const auto& [s, c] : v.left_out_by_status) lo.num(s, static_cast<double>(c));
      JsonObject j;
      j.str("variant", v.variant).num(sobol ? "base_points" : "rows", static_cast<double>(v.used)).num("left_out", static_cast<double>(v.left_out));
      if (sobol) j.num("base_points_not_in_file", static_cast<double>(v.not_in_file));
      j.object("left_out_rows_by_status", lo).num("mean", v.mean).num("variance", v.variance).boolean("degenerate", v.degenerate);
      j.raw("keys", "[" + ks + "]");
      vs += (vs.empty() ? "" : ", ") + j.str();
    }
    JsonObject top;
    top.str("file", r.file).str("metric", r.metric).str("method", r.method).num("seed", static_cast<double>(r.seed));
    top.boolean("complete", r.complete).num("rows", static_cast<double>(r.rows)).num("expected_rows", static_cast<double>(r.expected_rows));
    top.num("confidence", r.confidence).raw("variants", "[" + vs + "]");
    return top.str() + "\n";
  }
  std::ostringstream out;
  char b[256];
  out << r.file << ": sensitivity of " << r.metric << " ("
      << (sobol ? "Sobol' indices, " + std::to_string(r.bootstrap) + " bootstrap resamples" : "R2-HSIC, " + std::to_string(r.permutations) + " permutations")
      << ")\n";
  if (!r.complete)
    out << "PARTIAL file (complete = 0): " << r.rows << " of " << r.expected_rows
        << " rows; these indices are of the runs flown so far, which a stop does not choose at random: resume it for the campaign's\n";
  for (const auto& v : r.variants) {
    out << "\n" << v.variant << ": " << v.used << (sobol ? " base points" : " rows");
    if (v.not_in_file > 0) out << ", " << v.not_in_file << " base points not in this partial file";
    if (v.left_out > 0) {
      out << ", " << v.left_out << (sobol ? " base points" : " rows") << " left out (a row without a value:";
      for (const auto& [s, c] : v.left_out_by_status) out << " " << s << " " << c;
      out << ")";
    }
    std::snprintf(b, sizeof b, "; mean %.4g, variance %.4g\n", v.mean, v.variance);
    out << b;
    if (v.degenerate) {
      out << "  the output is constant here: no index is defined\n";
      continue;
    }
    std::vector<const KeySensitivity*> ranked;
    for (const auto& k : v.keys) ranked.push_back(&k);
    std::stable_sort(ranked.begin(), ranked.end(), [&](const KeySensitivity* a, const KeySensitivity* c) {
      return sobol ? a->ST > c->ST : a->r2 > c->r2;
    });
    if (sobol) out << "  key                              S    [95% CI]               ST   [95% CI]\n";
    else out << "  key                              R2-HSIC   p\n";
    for (const auto* k : ranked) {
      if (sobol) {
        std::snprintf(b, sizeof b, "  %-28s %7.3f [%6.3f, %6.3f]   %6.3f [%6.3f, %6.3f]\n", k->key.c_str(), k->S, k->S_low, k->S_high, k->ST,
                      k->ST_low, k->ST_high);
      } else {
        char p[32] = "none";
        if (!std::isnan(k->p_value)) std::snprintf(p, sizeof p, "%.3g", k->p_value);
        std::snprintf(b, sizeof b, "  %-28s %8.4f  %s%s\n", k->key.c_str(), k->r2, p, k->categorical ? "  (choice)" : "");
      }
      out << b;
    }
  }
  return out.str();
}

}  // namespace ftcmc::campaign
