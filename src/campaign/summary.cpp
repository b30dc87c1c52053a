#include "campaign/summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "campaign/record.h"
#include "campaign/spec.h"
#include "io/ini.h"
#include "sim/monitor.h"
#include "stats/order_statistics.h"
#include "stats/stats.h"
#include "util/error.h"
#include "util/json.h"
#include "util/units.h"

namespace ftcmc::campaign {

using namespace io;  // the generic adapters: INI, HDF5, paths

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kLevels[3] = {0.5, 0.9, 0.99};
constexpr std::size_t kBlock = 8192;  // rows per read: enough to amortise a read, small in memory

}  // namespace

CampaignSummary summarize(const RowColumns& rows, const std::vector<std::string>& variant_names, bool complete, long run_begin,
                          long run_end, const std::string& file) {
  auto bad = [&](const std::string& what) { throw InputError(file, 0, "", what); };
  CampaignSummary s;
  s.complete = complete;
  s.runs = run_end - run_begin;
  const std::size_t V = variant_names.size(), n = rows.rows();
  if (V == 0) bad("no variants in /summary/variants");
  for (const char* c : {"/runs/variant", "/runs/status"})
    if (rows.length(c) != n) bad(std::string("/runs/run and ") + c + " differ in length (" + std::to_string(n) + ", " + std::to_string(rows.length(c)) + ")");
  for (const auto& m : metric_fields())
    if (rows.length(std::string("/runs/") + m.name) != n)
      bad(std::string("/runs/") + m.name + " has " + std::to_string(rows.length(std::string("/runs/") + m.name)) + " rows, /runs/run " + std::to_string(n));
  if (static_cast<double>(n) > static_cast<double>(s.runs) * static_cast<double>(V))
    bad("/runs holds " + std::to_string(n) + " rows, more than its " + std::to_string(s.runs) + " runs x " + std::to_string(V) + " variants");
  s.variants.resize(V);
  for (std::size_t v = 0; v < V; ++v) {
    s.variants[v].variant = variant_names[v];
    s.variants[v].status_counts.assign(sim::kRunStatusCount, 0);
  }
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t a = 0; a < V; ++a)
    for (std::size_t b = a + 1; b < V; ++b) {
      pairs.emplace_back(a, b);
      PairComparison pc;
      pc.a = variant_names[a];
      pc.b = variant_names[b];
      s.pairs.push_back(pc);
    }

  // Rows in blocks, grouped by run (the rows of a run are adjacent): each block's run, variant and
  // status are checked before use, and `per_run` sees every run's rows at once.
  std::vector<double> run(kBlock), var(kBlock), st(kBlock), x(kBlock);
  auto index = [&](double v, double lo, double hi, const char* name, std::size_t i) {
    if (!(v >= lo && v < hi && v == std::floor(v)))
      bad(std::string("/runs/") + name + "[" + std::to_string(i) + "] = " + JsonObject::number(v) + " is outside " +
          JsonObject::number(lo) + ".." + JsonObject::number(hi - 1));
    return static_cast<long>(v);
  };
  // Visits each run: the values of `column` (or NaN) and the statuses (-1: no row) per variant.
  auto for_each_run = [&](const char* column, auto&& per_run) {
    std::vector<double> vals(V, kNaN);
    std::vector<int> status(V, -1);
    long cur = -1, prev_key = -1;
    for (std::size_t b0 = 0; b0 < n; b0 += kBlock) {
      const std::size_t m = std::min(kBlock, n - b0);
      rows.read("/runs/run", b0, m, run.data());
      rows.read("/runs/variant", b0, m, var.data());
      rows.read("/runs/status", b0, m, st.data());
      if (column) rows.read(column, b0, m, x.data());
      for (std::size_t i = 0; i < m; ++i) {
        const long k = index(run[i], static_cast<double>(run_begin), static_cast<double>(run_end), "run", b0 + i);
        const auto v = static_cast<std::size_t>(index(var[i], 0, static_cast<double>(V), "variant", b0 + i));
        const int sv = static_cast<int>(index(st[i], 0, sim::kRunStatusCount, "status", b0 + i));
        const long key = k * static_cast<long>(V) + static_cast<long>(v);
        if (key <= prev_key) bad("/runs is not sorted by run and variant, or holds run " + std::to_string(k) + ", variant " + variant_names[v] + " twice");
        prev_key = key;
        if (k != cur) {
          if (cur >= 0) per_run(vals, status);
          std::fill(vals.begin(), vals.end(), kNaN);
          std::fill(status.begin(), status.end(), -1);
          cur = k;
        }
        vals[v] = column ? x[i] : kNaN;
        status[v] = sv;
      }
    }
    if (cur >= 0) per_run(vals, status);
  };

  // Counts, rates and McNemar's discordant pairs.
  const int invalid = static_cast<int>(sim::RunStatus::InvalidInput);
  auto failed = [](int st) { return sim::is_failure(static_cast<sim::RunStatus>(st)); };
  for_each_run(nullptr, [&](const std::vector<double>&, const std::vector<int>& status) {
    for (std::size_t v = 0; v < V; ++v) {
      if (status[v] < 0) continue;
      auto& vs = s.variants[v];
      ++vs.runs;
      ++vs.status_counts[static_cast<std::size_t>(status[v])];
      if (status[v] == invalid) ++vs.invalid;
      else if (failed(status[v])) ++vs.failures;
    }
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      const int a = status[pairs[p].first], b = status[pairs[p].second];
      if (a < 0 || b < 0 || a == invalid || b == invalid) continue;
      if (failed(a) && !failed(b)) ++s.pairs[p].a_fail_b_ok;
      if (!failed(a) && failed(b)) ++s.pairs[p].b_fail_a_ok;
    }
  });
  for (auto& vs : s.variants) {
    const long valid = vs.runs - vs.invalid;
    vs.failure_rate = valid ? static_cast<double>(vs.failures) / valid : kNaN;
    std::tie(vs.ci_low, vs.ci_high) = stats::clopper_pearson(vs.failures, valid);
  }
  for (auto& pc : s.pairs) pc.mcnemar_p = stats::mcnemar_exact(pc.a_fail_b_ok, pc.b_fail_a_ok);

  // Quantiles of each metric by variant (groups 0..V-1) and of the paired differences a - b over the
  // runs where both are finite (groups V + pair), exact, in passes over the column.
  const std::vector<double> levels(std::begin(kLevels), std::end(kLevels));
  for (const auto& m : metric_fields()) {
    const std::string column = std::string("/runs/") + m.name;
    std::vector<double> buf_v;
    std::vector<std::uint32_t> buf_g;
    const auto q = stats::grouped_quantiles(
        [&](stats::GroupedBlock visit) {
          for_each_run(column.c_str(), [&](const std::vector<double>& vals, const std::vector<int>& status) {
            for (std::size_t v = 0; v < V; ++v)
              if (status[v] >= 0) buf_v.push_back(vals[v]), buf_g.push_back(static_cast<std::uint32_t>(v));
            for (std::size_t p = 0; p < pairs.size(); ++p) {
              const double a = vals[pairs[p].first], b = vals[pairs[p].second];
              if (status[pairs[p].first] >= 0 && status[pairs[p].second] >= 0 && std::isfinite(a) && std::isfinite(b))
                buf_v.push_back(a - b), buf_g.push_back(static_cast<std::uint32_t>(V + p));
            }
            if (buf_v.size() >= kBlock) {
              visit(buf_v.data(), buf_g.data(), buf_v.size());
              buf_v.clear(), buf_g.clear();
            }
          });
          visit(buf_v.data(), buf_g.data(), buf_v.size());
          buf_v.clear(), buf_g.clear();
        },
        V + pairs.size(), levels);
    for (std::size_t v = 0; v < V; ++v) s.variants[v].quantiles[m.name] = q[v];
    for (std::size_t p = 0; p < pairs.size(); ++p) s.pairs[p].median_difference[m.name] = q[V + p][0];
  }
  return s;
}

void write_summary(H5Writer& w, const CampaignSummary& s) {
  const std::size_t V = s.variants.size();
  std::vector<std::string> names;
  std::vector<double> runs, fails, rate, lo, hi, counts;
  for (const auto& v : s.variants) {
    names.push_back(v.variant);
    runs.push_back(static_cast<double>(v.runs));
    fails.push_back(static_cast<double>(v.failures));
    rate.push_back(v.failure_rate);
    lo.push_back(v.ci_low);
    hi.push_back(v.ci_high);
    for (long c : v.status_counts) counts.push_back(static_cast<double>(c));
  }
  std::vector<std::string> st;
  for (int i = 0; i < sim::kRunStatusCount; ++i) st.push_back(sim::status_name(static_cast<sim::RunStatus>(i)));
  w.dataset_strings("/summary/variants", names, "controller variants, the row order of every /summary dataset");
  w.dataset_strings("/summary/status_names", st, "run status names, the column order of status_counts");
  w.dataset_2d("/summary/status_counts", counts, V, st.size(), "1", "runs by variant (rows) and status (columns)");
  w.dataset("/summary/runs", runs, "1", "runs per variant");
  w.dataset("/summary/failures", fails, "1", "runs whose status is not ok");
  w.dataset("/summary/failure_rate", rate, "1", "failures / runs");
  w.dataset("/summary/failure_rate_ci_low", lo, "1", "95 % Clopper-Pearson interval, lower end");
  w.dataset("/summary/failure_rate_ci_high", hi, "1", "95 % Clopper-Pearson interval, upper end");
  w.dataset("/summary/quantile_levels", {kLevels[0], kLevels[1], kLevels[2]}, "1", "quantile levels of /summary/quantiles/*");
  for (const auto& m : sim::metric_fields()) {
    std::vector<double> q;
    for (const auto& v : s.variants)
      for (double x : v.quantiles.at(m.name)) q.push_back(x);
    w.dataset_2d(std::string("/summary/quantiles/") + m.name, q, V, 3, m.units,
                 std::string("50/90/99 % quantiles by variant: ") + m.long_name);
  }
  w.attribute("/summary", "complete", std::string(s.complete ? "1" : "0"));
}


namespace {

// The /runs columns of a file read back.
class FileRows : public RowColumns {
 public:
  explicit FileRows(const H5Reader& f) : f_(f), n_(f.length("/runs/run")) {}
  std::size_t rows() const override { return n_; }
  std::size_t length(const std::string& c) const override { return f_.length(c); }
  void read(const std::string& c, std::size_t offset, std::size_t count, double* out) const override { f_.read_doubles(c, offset, count, out); }

 private:
  const H5Reader& f_;
  std::size_t n_;
};

}  // namespace

CampaignSummary read_summary(const std::string& file) {
  const H5Reader f(file);
  const auto version = f.attribute_if("/", "format_version");
  if (!version || !f.has("/summary/variants") || !f.has("/runs/run"))
    throw InputError(file, 0, "", "not an ftcmc campaign output (no format_version, /runs or /summary)");
  if (*version != "1")
    throw InputError(file, 0, "", "campaign file format version '" + escaped_excerpt(*version) + "'; this ftcmc reads version 1");
  const std::vector<std::string> vlist = f.strings("/summary/variants");
  if (vlist.empty() || vlist.size() > 64) throw InputError(file, 0, "", "/summary/variants lists " + std::to_string(vlist.size()) + " variants");
  const auto runs = parse_integer(f.attribute("/", "runs"));
  if (!runs || *runs < 1 || *runs > kMaxRuns) throw InputError(file, 0, "", "the root attribute 'runs' is not a run count");
  long begin = 0, end = static_cast<long>(*runs);
  if (const auto rb = f.attribute_if("/", "run_begin")) {
    const auto b = parse_integer(*rb), e = parse_integer(f.attribute("/", "run_end"));
    if (!b || !e || *b < 0 || *e <= *b || *e > *runs) throw InputError(file, 0, "", "the run range attributes are not a range of the campaign's runs");
    begin = static_cast<long>(*b), end = static_cast<long>(*e);
  }
  const std::string complete = f.attribute("/", "complete");
  if (complete != "0" && complete != "1") throw InputError(file, 0, "", "the root attribute 'complete' is neither 0 nor 1");
  return summarize(FileRows(f), vlist, complete == "1", begin, end, file);
}

std::string format_summary(const CampaignSummary& s, bool json) {
  static const char* main_metrics[] = {"att_rms_phi", "att_rms_theta", "att_rms_psi", "att_max_phi", "att_max_theta",
                                       "recovery_time", "safety_margin", "altitude_loss", "alpha_max",
                                       "actuator_est_rms_e", "gyro_est_rms_p", "wall_time"};
  std::ostringstream o;
  if (json) {
    std::string vs;
    for (const auto& v : s.variants) {
      JsonObject j, q, counts;
      for (int i = 0; i < sim::kRunStatusCount; ++i) counts.num(sim::status_name(static_cast<sim::RunStatus>(i)), static_cast<double>(v.status_counts[static_cast<std::size_t>(i)]));
      for (const auto& [name, vals] : v.quantiles) q.array(name, vals);
      j.str("variant", v.variant).num("runs", static_cast<double>(v.runs)).num("failures", static_cast<double>(v.failures));
      j.num("invalid_input", static_cast<double>(v.invalid));
      j.num("failure_rate", v.failure_rate).array("failure_rate_ci95", {v.ci_low, v.ci_high}).object("status_counts", counts);
      j.object("quantiles_50_90_99", q);
      vs += (vs.empty() ? "" : ", ") + j.str();
    }
    std::string ps;
    for (const auto& p : s.pairs) {
      JsonObject j, md;
      for (const auto& [name, v] : p.median_difference) md.num(name, v);
      j.str("a", p.a).str("b", p.b).num("a_fail_b_ok", static_cast<double>(p.a_fail_b_ok));
      j.num("b_fail_a_ok", static_cast<double>(p.b_fail_a_ok)).num("mcnemar_p", p.mcnemar_p).object("median_difference_a_minus_b", md);
      ps += (ps.empty() ? "" : ", ") + j.str();
    }
    JsonObject top;
    top.boolean("complete", s.complete).num("runs", static_cast<double>(s.runs)).raw("variants", "[" + vs + "]").raw("pairs", "[" + ps + "]");
    return top.str() + "\n";
  }
  char b[512];
  std::snprintf(b, sizeof b, "%s: %ld runs x %zu variants\n\n", s.complete ? "complete" : "INCOMPLETE (resume it)", s.runs, s.variants.size());
  o << b;
  int w = 12;  // the column of variant names: the longest name
  for (const auto& v : s.variants) w = std::max(w, static_cast<int>(v.variant.size()));
  std::snprintf(b, sizeof b, "%-*sruns  failures  rate     95%% CI (Clopper-Pearson)   ", w + 3, "variant");
  o << b << "ok / loss_of_control / stall / envelope / non_finite / solver / timeout / invalid_input\n";
  for (const auto& v : s.variants) {
    std::snprintf(b, sizeof b, "%-*s %5ld  %8ld  %6.2f%%  [%6.2f%%, %6.2f%%]          ", w + 1, v.variant.c_str(), v.runs, v.failures,
                  100 * v.failure_rate, 100 * v.ci_low, 100 * v.ci_high);
    o << b;
    for (std::size_t i = 0; i < v.status_counts.size(); ++i) o << (i ? " / " : "") << v.status_counts[i];
    o << "\n";
  }
  o << "\nquantiles 50 / 90 / 99 %  (angles in deg, rates in deg/s)\n";
  const double d = units::kDegPerRad;
  for (const char* m : main_metrics) {
    const bool ang = std::string(m).find("att_") == 0 || std::string(m) == "alpha_max" || std::string(m).find("_est_") != std::string::npos;
    o << "  " << m << "\n";
    for (const auto& v : s.variants) {
      const auto& q = v.quantiles.at(m);
      if (std::isnan(q[0]) && std::isnan(q[1]) && std::isnan(q[2]))  // a law without that estimate
        std::snprintf(b, sizeof b, "    %-*s %10s %10s %10s\n", w + 1, v.variant.c_str(), "none", "none", "none");
      else
        std::snprintf(b, sizeof b, "    %-*s %10.4g %10.4g %10.4g\n", w + 1, v.variant.c_str(), q[0] * (ang ? d : 1), q[1] * (ang ? d : 1), q[2] * (ang ? d : 1));
      o << b;
    }
  }
  o << "\npaired comparisons (same runs): McNemar exact test on failures, median difference a - b\n";
  for (const auto& p : s.pairs) {
    std::snprintf(b, sizeof b, "  %-*s vs %-*s  a fails/b ok %4ld, b fails/a ok %4ld, p = %.3g;  median d(att_rms_theta) %+.4f deg, d(safety_margin) %+.4f\n",
                  w, p.a.c_str(), w, p.b.c_str(), p.a_fail_b_ok, p.b_fail_a_ok, p.mcnemar_p, p.median_difference.at("att_rms_theta") * d,
                  p.median_difference.at("safety_margin"));
    o << b;
  }
  return o.str();
}

}  // namespace ftcmc::campaign
