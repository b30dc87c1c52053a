#include "store/summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "campaign/design.h"
#include "store/file_facts.h"
#include "store/output.h"
#include "store/record.h"
#include "campaign/spec.h"
#include "io/ini.h"
#include "sim/monitor.h"
#include "stats/order_statistics.h"
#include "stats/stats.h"
#include "util/error.h"
#include "util/json.h"
#include "util/units.h"
#include "store/layout.h"

namespace ftcmc::campaign {

using namespace io;  // the generic adapters: INI, HDF5, paths

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kLevels[3] = {0.5, 0.9, 0.99};
constexpr std::size_t kBlock = 8192;  // rows per read: enough to amortise a read, small in memory

}  // namespace

CampaignSummary summarize(const RowColumns& rows, const std::vector<std::string>& variant_names, bool complete, long run_begin,
                          long run_end, const std::string& file, const SummaryRows& of, const std::vector<double>& levels_in) {
  auto bad = [&](const std::string& what) { throw InputError(file, 0, "", what); };
  CampaignSummary s;
  s.complete = complete;
  s.runs = run_end - run_begin;
  s.run_begin = run_begin;
  s.run_end = run_end;
  s.rows_of = of;
  s.levels = levels_in.empty() ? std::vector<double>(std::begin(kLevels), std::end(kLevels)) : levels_in;
  const std::size_t V = variant_names.size(), n = rows.rows();
  s.rows = static_cast<long>(n);
  // A Saltelli design's points are its A and B rows; the rest re-combine their coordinates.
  const bool ab_only = of.of == SummaryRows::Of::Saltelli && of.rows_per_base > 2;
  auto counts = [&](long run) { return !ab_only || static_cast<std::size_t>(run) % of.rows_per_base <= 1; };
  if (V == 0) bad("no variants in /summary/variants");
  for (const std::string& c : {layout::kVariant, layout::kStatus})
    if (rows.length(c) != n) bad(std::string("/runs/run and ") + c + " differ in length (" + std::to_string(n) + ", " + std::to_string(rows.length(c)) + ")");
  for (const auto& m : metric_fields())
    if (rows.length(layout::kRunsPrefix + m.name) != n)
      bad(layout::kRunsPrefix + m.name + " has " + std::to_string(rows.length(layout::kRunsPrefix + m.name)) + " rows, /runs/run " + std::to_string(n));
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
      bad(layout::kRunsPrefix + name + "[" + std::to_string(i) + "] = " + JsonObject::number(v) + " is outside " +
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
      rows.read(layout::kRun, b0, m, run.data());
      rows.read(layout::kVariant, b0, m, var.data());
      rows.read(layout::kStatus, b0, m, st.data());
      if (column) rows.read(column, b0, m, x.data());
      for (std::size_t i = 0; i < m; ++i) {
        const long k = index(run[i], static_cast<double>(run_begin), static_cast<double>(run_end), "run", b0 + i);
        const auto v = static_cast<std::size_t>(index(var[i], 0, static_cast<double>(V), "variant", b0 + i));
        const int sv = static_cast<int>(index(st[i], 0, sim::kRunStatusCount, "status", b0 + i));
        const long key = k * static_cast<long>(V) + static_cast<long>(v);
        if (key <= prev_key) bad("/runs is not sorted by run and variant, or holds run " + std::to_string(k) + ", variant " + variant_names[v] + " twice");
        prev_key = key;
        if (k != cur) {
          if (cur >= 0 && counts(cur)) per_run(vals, status);
          std::fill(vals.begin(), vals.end(), kNaN);
          std::fill(status.begin(), status.end(), -1);
          cur = k;
        }
        vals[v] = column ? x[i] : kNaN;
        status[v] = sv;
      }
    }
    if (cur >= 0 && counts(cur)) per_run(vals, status);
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
  // A search's rows are where it chose to look: their failure fraction estimates no probability.
  const bool search = of.of == SummaryRows::Of::Search;
  for (auto& vs : s.variants) {
    const long valid = vs.runs - vs.invalid;
    vs.failure_rate = valid && !search ? static_cast<double>(vs.failures) / valid : kNaN;
    std::tie(vs.ci_low, vs.ci_high) = search ? std::pair<double, double>(kNaN, kNaN) : stats::clopper_pearson(vs.failures, valid);
  }
  std::vector<double> p_raw;
  for (auto& pc : s.pairs) p_raw.push_back(pc.mcnemar_p = search ? kNaN : stats::mcnemar_exact(pc.a_fail_b_ok, pc.b_fail_a_ok));
  const std::vector<double> p_holm = stats::holm_adjust(p_raw);
  for (std::size_t i = 0; i < s.pairs.size(); ++i) s.pairs[i].mcnemar_p_holm = p_holm[i];

  // Quantiles of each metric by variant (groups 0..V-1) and of the paired differences a - b over the
  // runs where both are finite (groups V + pair), exact, in passes over the column.
  const std::vector<double>& levels = s.levels;
  for (const auto& m : metric_fields()) {
    const std::string column = layout::kRunsPrefix + m.name;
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
  w.dataset_strings(layout::kSummaryVariants, names, "controller variants, the row order of every /summary dataset");
  w.dataset_strings("/summary/status_names", st, "run status names, the column order of status_counts");
  w.dataset_2d("/summary/status_counts", counts, V, st.size(), "1", "runs by variant (rows) and status (columns)");
  w.dataset("/summary/runs", runs, "1", "runs per variant");
  w.dataset("/summary/failures", fails, "1", "runs whose status is not ok");
  w.dataset("/summary/failure_rate", rate, "1", "failures / runs");
  w.dataset("/summary/failure_rate_ci_low", lo, "1", "95 % Clopper-Pearson interval, lower end");
  w.dataset("/summary/failure_rate_ci_high", hi, "1", "95 % Clopper-Pearson interval, upper end");
  w.dataset("/summary/quantile_levels", s.levels, "1", "quantile levels of /summary/quantiles/*");
  for (const auto& m : sim::metric_fields()) {
    std::vector<double> q;
    for (const auto& v : s.variants)
      for (double x : v.quantiles.at(m.name)) q.push_back(x);
    w.dataset_2d(std::string("/summary/quantiles/") + m.name, q, V, s.levels.size(), m.units,
                 std::string("50/90/99 % quantiles by variant: ") + m.long_name);
  }
  w.attribute("/summary", "complete", std::string(s.complete ? "1" : "0"));
}


namespace {

// The /runs columns of a file read back.
class FileRows : public RowColumns {
 public:
  explicit FileRows(const H5Reader& f)
      : f_(f), n_(f.length(layout::kRun)), predates_(file_predates_added_metrics(f)) {}
  std::size_t rows() const override { return n_; }
  std::size_t length(const std::string& c) const override { return not_measured(c) ? n_ : f_.length(c); }
  void read(const std::string& c, std::size_t offset, std::size_t count, double* out) const override {
    if (not_measured(c)) std::fill(out, out + count, std::numeric_limits<double>::quiet_NaN());
    else f_.read_doubles(c, offset, count, out);
  }

 private:
  // A metric added since the build that wrote the file: NaN in each row, as a merge of its shards writes it.
  bool not_measured(const std::string& c) const {
    const std::string prefix = layout::kRunsPrefix;
    return predates_ && c.compare(0, prefix.size(), prefix) == 0 && metric_added_since(c.substr(prefix.size()));
  }
  const H5Reader& f_;
  std::size_t n_;
  bool predates_;
};

}  // namespace

namespace {

// /timeseries/index_*: each history row names a (run, variant) of /runs, in the /runs order, once;
// its length is within the table's width. Checked in blocks against /runs, in flat memory.
void check_history_index(const H5Reader& f, std::size_t V) {
  if (!f.has(layout::kIndexRun)) return;
  const std::string& file = f.path();
  auto bad = [&](const std::string& what) { throw InputError(file, 0, "", what); };
  const std::size_t h = f.length(layout::kIndexRun), n = f.length(layout::kRun);
  if (f.length(layout::kIndexVariant) != h || f.length(layout::kLength) != h) bad("/timeseries indices differ in length");
  if (h > n) bad("/timeseries holds more rows than /runs");
  std::size_t width = 0;
  if (h > 0) {
    const auto [rows, cols] = f.shape2("/timeseries/phi");
    if (rows != h) bad("/timeseries/phi does not have a row per index");
    width = cols;
  }
  std::vector<double> hr(kBlock), hv(kBlock), hl(kBlock), rr(kBlock), rv(kBlock);
  std::size_t at = 0, have = 0, base = 0;  // the /runs cursor: rows [base, base + have) are in rr, rv
  double prev = -1;
  for (std::size_t b0 = 0; b0 < h; b0 += kBlock) {
    const std::size_t m = std::min(kBlock, h - b0);
    f.read_doubles(layout::kIndexRun, b0, m, hr.data());
    f.read_doubles(layout::kIndexVariant, b0, m, hv.data());
    f.read_doubles(layout::kLength, b0, m, hl.data());
    for (std::size_t i = 0; i < m; ++i) {
      const auto row = [&] { return "/timeseries/index_*[" + std::to_string(b0 + i) + "]"; };
      if (!(hv[i] >= 0 && hv[i] < static_cast<double>(V) && hv[i] == std::floor(hv[i]))) bad(row() + ": variant is out of range");
      if (!(hl[i] >= 1 && hl[i] <= static_cast<double>(width) && hl[i] == std::floor(hl[i]))) bad("/timeseries/length[" + std::to_string(b0 + i) + "] is out of range");
      if (!(hr[i] >= 0 && hr[i] <= 9e15 && hr[i] == std::floor(hr[i]))) bad(row() + ": run is out of range");
      const double key = hr[i] * static_cast<double>(V) + hv[i];
      if (key <= prev) bad(row() + ": the history rows are not in the /runs order, or one is there twice");
      prev = key;
      // The /runs row of the same key, ahead of the cursor.
      for (;;) {
        if (at == base + have) {
          base = at, have = std::min(kBlock, n - at);
          if (have == 0) bad(row() + ": (run " + JsonObject::number(hr[i]) + ", variant " + JsonObject::number(hv[i]) + ") has no /runs row");
          f.read_doubles(layout::kRun, base, have, rr.data());
          f.read_doubles(layout::kVariant, base, have, rv.data());
        }
        const double k = rr[at - base] * static_cast<double>(V) + rv[at - base];
        ++at;
        if (k == key) break;
        if (k > key) bad(row() + ": (run " + JsonObject::number(hr[i]) + ", variant " + JsonObject::number(hv[i]) + ") has no /runs row");
      }
    }
  }
}

// A search's result, from the group it wrote, as "name: value" lines.
std::vector<std::string> search_result(const H5Reader& f, const std::string& search) {
  std::vector<std::string> out;
  const char* g = search == "subset" || search == "ce" || search == "is" ? "/rare" : "/falsify";
  if (!f.has(g)) {
    out.push_back(std::string("result: none stored (no ") + g + " group: the search did not finish)");
    return out;
  }
  auto add = [&](const char* label, const char* attr) {
    const auto v = f.attribute_text_if(g, attr);
    if (!v) return;
    const auto x = io::parse_number(*v);
    std::string shown = *v;
    if (x && !io::parse_integer(*v)) {  // a measured number: 4 significant digits
      char b[32];
      std::snprintf(b, sizeof b, "%.4g", *x);
      shown = b;
    }
    out.push_back(std::string(label) + ": " + shown);
  };
  if (search == "subset") {
    add("failure probability p_f", "pf");
    add("its coefficient of variation", "cov");
    add("CoV upper bound (levels fully correlated)", "cov_upper");
    add("stopped", "stop");
    add("simulations of the estimate", "evaluations");
    add("simulations of the noise check", "noise_check_evaluations");
    add("noise check: boundary samples that failed under fresh noise", "noise_flipped");
    add("of the samples checked", "noise_check_points");
    add("stated CoV reliable under the noise (1), not (0), not checked (-1)", "cov_reliable");
    add("smallest margin found", "worst_margin");
    add("at run", "worst_run");
  } else if (search == "ce" || search == "is") {
    add("failure probability p_f", "pf");
    add("its coefficient of variation (from the final sample's weights)", "cov");
    add("effective sample size of the failing final samples", "ess");
    if (search == "ce") add("converged (a stage's threshold reached 0)", "converged");
    add("simulations of the estimate", "evaluations");
    add("simulations of the design-point search from --from", "design_point_evaluations");
    add("smallest margin found", "worst_margin");
    add("at run", "worst_run");
  } else {
    add("falsified (a run with margin <= 0)", "falsified");
    add("smallest margin found", "best_margin");
    add("at run", "best_run");
    add("simulations", "evaluations");
    add("budget", "budget");
  }
  return out;
}

}  // namespace

CampaignSummary read_summary(const std::string& file) {
  const H5Reader f(file);
  const FileFacts x = read_file_facts(f);  // the stored campaign, its attributes, range and row count
  if (!f.has(layout::kSummaryVariants)) throw InputError(file, 0, "", "not an ftcmc campaign output (no /summary)");
  const std::vector<std::string> vlist = f.strings(layout::kSummaryVariants);
  if (vlist != x.variants) throw InputError(file, 0, "", "/summary/variants is not the stored campaign's list of variants");
  SummaryRows of;
  if (x.kind == FileFacts::Kind::Search) of.of = SummaryRows::Of::Search;
  if (x.design == "saltelli") of = {SummaryRows::Of::Saltelli, saltelli_rows(x.keys.size())};
  CampaignSummary s = summarize(FileRows(f), vlist, x.complete, x.run_begin, x.run_end, file, of);
  check_history_index(f, vlist.size());  // against /runs, which summarize found sorted and in range
  s.kind = x.describe();
  s.validity = f.attribute_if("/", "validity").value_or("");
  s.base_points = x.base_points;
  s.campaign_runs = x.runs;
  if (x.kind == FileFacts::Kind::Search) {
    s.search_result = search_result(f, x.search);
    s.runs = x.runs;
  }
  return s;
}

}  // namespace ftcmc::campaign
