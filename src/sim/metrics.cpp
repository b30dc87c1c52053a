#include "sim/metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "control/ndi.h"

namespace ftcmc::sim {

namespace {
WindowStats stats(const std::vector<double>& t, const std::vector<double>& a, const std::vector<double>* b,
                  double from, double to, bool wrap) {
  WindowStats w;
  w.from_s = from;
  w.to_s = to;
  double s2 = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < from || t[i] > to) continue;
    double e = b ? a[i] - (*b)[i] : a[i];
    if (wrap) e = control::wrap_pi(e);
    s2 += e * e;
    w.max = std::max(w.max, std::abs(e));
    ++w.samples;
  }
  w.rms = w.samples ? std::sqrt(s2 / w.samples) : 0.0;
  return w;
}
}  // namespace

RunMetrics compute_metrics(const TimeSeries& ts, const Scenario& s) {
  RunMetrics m;
  if (ts.channels().empty()) return m;  // no history kept (simulation.log = none): nothing to window
  const auto& t = ts.column("time");
  const double t_end = t.empty() ? 0.0 : t.back();
  const double onset = std::min(s.faults.first_onset(), t_end);
  static const char* att[3] = {"phi", "theta", "psi"};
  static const char* rate[3] = {"p", "q", "r"};
  static const char* surf[3] = {"e", "a", "r"};
  for (int i = 0; i < 3; ++i) {
    m.tracking[i] = stats(t, ts.column(att[i]), &ts.column(std::string(att[i]) + "_ref"), onset, t_end, true);
    const double g0 = s.faults.gyro[i].first_onset();
    m.gyro_estimate[i] = stats(t, ts.column(std::string("gyro_fault_est_") + rate[i]),
                               &ts.column(std::string("gyro_fault_") + rate[i]), std::isfinite(g0) ? g0 + 3 : t_end + 1, t_end, false);
    const double a0 = s.faults.surface[i].first_onset();
    const double to = s.icing.eta_final > 0 ? std::min(t_end, s.icing.onset_s) : t_end;
    const double from = std::isfinite(a0) ? a0 + 5 : t_end + 1;
    const auto& truth = ts.column(std::string("actuator_fault_") + surf[i]);
    m.actuator_estimate[i] = stats(t, ts.column(std::string("actuator_fault_est_") + surf[i]), &truth, from, to, false);
    m.actuator_fault_rms[i] = stats(t, truth, nullptr, from, to, false).rms;
    const auto& d = ts.column(std::string("delta_") + surf[i]);
    for (double v : d) m.max_surface[i] = std::max(m.max_surface[i], std::abs(v));
  }
  return m;
}

}  // namespace ftcmc::sim
