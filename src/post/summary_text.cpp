#include "post/summary_text.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "sim/monitor.h"
#include "store/output.h"
#include "util/json.h"
#include "util/units.h"

namespace ftcmc::campaign {

namespace {
// A level as a percentage without trailing zeros: 0.5 -> "50", 0.025 -> "2.5".
std::string format_level(double l) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", 100 * l);
  return b;
}
}  // namespace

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
      if (s.levels == std::vector<double>{0.5, 0.9, 0.99}) j.object("quantiles_50_90_99", q);
      j.array("quantile_levels", s.levels).object("quantiles", q);
      vs += (vs.empty() ? "" : ", ") + j.str();
    }
    std::string ps;
    for (const auto& p : s.pairs) {
      JsonObject j, md;
      for (const auto& [name, v] : p.median_difference) md.num(name, v);
      j.str("a", p.a).str("b", p.b).num("a_fail_b_ok", static_cast<double>(p.a_fail_b_ok));
      j.num("b_fail_a_ok", static_cast<double>(p.b_fail_a_ok)).num("mcnemar_p", p.mcnemar_p).num("mcnemar_p_holm", p.mcnemar_p_holm).object("median_difference_a_minus_b", md);
      ps += (ps.empty() ? "" : ", ") + j.str();
    }
    JsonObject top;
    top.boolean("complete", s.complete).num("runs", static_cast<double>(s.runs)).num("rows", static_cast<double>(s.rows));
    if (!s.kind.empty()) top.str("kind", s.kind);
    if (!s.selection.empty()) top.str("selection", s.selection);
    if (!s.validity.empty()) top.str("validity", s.validity);
    top.num("run_begin", static_cast<double>(s.run_begin)).num("run_end", static_cast<double>(s.run_end));
    top.str("rates_over", s.rows_of.of == SummaryRows::Of::Search     ? "none: a search's rows are not a sample"
                          : s.rows_of.of == SummaryRows::Of::Saltelli ? "the A and B rows of the Saltelli design"
                                                                      : "every row");
    if (!s.search_result.empty()) {
      std::vector<std::string> lines(s.search_result.begin(), s.search_result.end());
      std::string arr;
      for (const auto& l : lines) arr += (arr.empty() ? "" : ", ") + JsonObject::quote(l);
      top.raw("search_result", "[" + arr + "]");
    }
    top.raw("variants", "[" + vs + "]").raw("pairs", "[" + ps + "]");
    return top.str() + "\n";
  }
  char b[512];
  const bool search = s.rows_of.of == SummaryRows::Of::Search;
  if (!s.kind.empty()) o << s.kind << "\n";
  if (!s.validity.empty()) {
    for (std::size_t at = 0, nl; (nl = s.validity.find('\n', at)) != std::string::npos; at = nl + 1)
      o << "WARNING: " << s.validity.substr(at, nl - at) << "\n";
    if (s.selection.empty()) o << "(the rows are marked in /runs/beyond_validity: split them with --by beyond_validity)\n";
  }
  if (search) {
    std::snprintf(b, sizeof b, "%s: %ld evaluations (rows) of a budget of %ld, %zu variant%s\n", s.complete ? "finished" : "INCOMPLETE (resume it)",
                  s.rows, s.runs, s.variants.size(), s.variants.size() == 1 ? "" : "s");
    o << b;
    for (const auto& l : s.search_result) o << "  " << l << "\n";
    o << "The rows are the points the search chose to fly, steered towards failure: their failure fraction is not a failure\n"
         "probability (rare's estimate is p_f above), and no interval is given for it.\n\n";
  } else if (!s.selection.empty()) {
    std::snprintf(b, sizeof b, "%s: %ld runs x %zu variants, %ld rows%s\n", s.selection.c_str(), s.runs, s.variants.size(), s.rows,
                  s.complete ? "" : " (of an INCOMPLETE file: resume it)");
    o << b;
    if (s.rows_of.of == SummaryRows::Of::Saltelli) o << "Saltelli design: the rates, quantiles and comparisons are over its A and B rows only.\n";
    o << "\n";
  } else {
    const bool part = s.campaign_runs > 0 && s.runs != s.campaign_runs;
    const std::string runs = part ? runs_text(s.run_begin, s.run_end) + " (" + std::to_string(s.runs) + " of the campaign's " +
                                        std::to_string(s.campaign_runs) + ")"
                                  : std::to_string(s.runs) + " runs";
    std::snprintf(b, sizeof b, "%s: %s x %zu variants, %ld rows\n", s.complete ? "complete" : "INCOMPLETE (resume it)", runs.c_str(),
                  s.variants.size(), s.rows);
    o << b;
    if (!s.complete)
      o << "The rates below are of the rows flown so far, which may not be a sample of the design (a stop keeps the runs that ended first).\n";
    if (s.rows_of.of == SummaryRows::Of::Saltelli)
      o << "Saltelli design (" << s.base_points << " base points): the rates, quantiles and comparisons are over its A and B rows only;\n"
        << "the AB rows re-combine their coordinates and are not further points of the design.\n";
    o << "\n";
  }
  int w = 12;  // the column of variant names: the longest name
  for (const auto& v : s.variants) w = std::max(w, static_cast<int>(v.variant.size()));
  if (search) {
    std::snprintf(b, sizeof b, "%-*srows  failures   ", w + 3, "variant");
    o << b << "ok / loss_of_control / stall / envelope / non_finite / solver / timeout / invalid_input\n";
    for (const auto& v : s.variants) {
      std::snprintf(b, sizeof b, "%-*s %5ld  %8ld   ", w + 1, v.variant.c_str(), v.runs, v.failures);
      o << b;
      for (std::size_t i = 0; i < v.status_counts.size(); ++i) o << (i ? " / " : "") << v.status_counts[i];
      o << "\n";
    }
    return o.str();
  }
  std::snprintf(b, sizeof b, "%-*sruns  failures  rate     95%% CI (Clopper-Pearson)   ", w + 3, "variant");
  o << b << "ok / loss_of_control / stall / envelope / non_finite / solver / timeout / invalid_input\n";
  for (const auto& v : s.variants) {
    std::snprintf(b, sizeof b, "%-*s %5ld  %8ld  %6.2f%%  [%6.2f%%, %6.2f%%]          ", w + 1, v.variant.c_str(), v.runs, v.failures,
                  100 * v.failure_rate, 100 * v.ci_low, 100 * v.ci_high);
    o << b;
    for (std::size_t i = 0; i < v.status_counts.size(); ++i) o << (i ? " / " : "") << v.status_counts[i];
    o << "\n";
  }
  std::string heading;
  for (double l : s.levels) heading += (heading.empty() ? "" : " / ") + format_level(l);
  o << "\nquantiles " << heading << " %  (angles in deg, rates in deg/s)\n";
  const double d = units::kDegPerRad;
  for (const char* m : main_metrics) {
    const bool ang = std::string(m).find("att_") == 0 || std::string(m) == "alpha_max" || std::string(m).find("_est_") != std::string::npos;
    o << "  " << m << "\n";
    for (const auto& v : s.variants) {
      const auto& q = v.quantiles.at(m);
      std::snprintf(b, sizeof b, "    %-*s", w + 1, v.variant.c_str());
      o << b;
      // All NaN: a law without that estimate.
      const bool none = std::all_of(q.begin(), q.end(), [](double x) { return std::isnan(x); });
      for (double x : q) {
        if (none) std::snprintf(b, sizeof b, " %10s", "none");
        else std::snprintf(b, sizeof b, " %10.4g", x * (ang ? d : 1));
        o << b;
      }
      o << "\n";
    }
  }
  o << "\npaired comparisons (same runs): McNemar exact test on failures, median difference a - b\n";
  if (s.pairs.size() > 1)
    o << "(Holm: the p adjusted for the " << s.pairs.size() << " comparisons; compare it, not p, with the level when any pair is read as a finding)\n";
  for (const auto& p : s.pairs) {
    std::snprintf(b, sizeof b, "  %-*s vs %-*s  a fails/b ok %4ld, b fails/a ok %4ld, p = %.3g;  median d(att_rms_theta) %+.4f deg, d(safety_margin) %+.4f",
                  w, p.a.c_str(), w, p.b.c_str(), p.a_fail_b_ok, p.b_fail_a_ok, p.mcnemar_p, p.median_difference.at("att_rms_theta") * d,
                  p.median_difference.at("safety_margin"));
    o << b;
    if (s.pairs.size() > 1) {
      std::snprintf(b, sizeof b, ";  Holm p = %.3g", p.mcnemar_p_holm);
      o << b;
    }
    o << "\n";
  }
  return o.str();
}

}  // namespace ftcmc::campaign
