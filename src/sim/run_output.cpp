#include "sim/run_output.h"

#include <cmath>
#include <cstdio>

#include "sim/metric_schema.h"
#include "io/hdf5_file.h"

namespace ftcmc::sim {

using namespace io;  // the generic adapters: INI, HDF5, paths

void write_run_h5(const std::string& out, const sim::ClosedLoopResult& r, const sim::RunMetrics& m,
                  const std::map<std::string, std::string>& attrs) {
  H5Writer w(out);
  w.group("/timeseries");
  for (std::size_t i = 0; i < r.series.channels().size(); ++i) {
    const auto& c = r.series.channels()[i];
    w.dataset("/timeseries/" + c.name, r.series.column(i), c.units, c.long_name);
  }
  for (const auto& [k, v] : attrs) w.attribute("/", k, v);
  // The first failure's time (a plot marks it; with failure.stop = false the history goes on past it).
  if (!attrs.count("t_fail") && std::isfinite(r.t_fail_s)) {
    char t[32];
    std::snprintf(t, sizeof t, "%.17g", r.t_fail_s);
    w.attribute("/", "t_fail", std::string(t));
  }
  if (r.ndo) {  // only a law with an NDO has one to describe
    const auto& g = r.ndo->gains;
    std::vector<double> er, ei;
    for (const auto& e : r.ndo->eigenvalues) er.push_back(e.real()), ei.push_back(e.imag());
    w.dataset("/ndo/l1", {g.l1[0], g.l1[1], g.l1[2]}, "1/s", "NDO gain L1 (diagonal)");
    w.dataset("/ndo/l2", {g.l2[0], g.l2[1], g.l2[2]}, "1/s^2", "NDO gain L2 (diagonal)");
    w.dataset("/ndo/eigenvalues_real", er, "1/s", "achieved error-system eigenvalues, real part");
    w.dataset("/ndo/eigenvalues_imag", ei, "1/s", "achieved error-system eigenvalues, imaginary part");
    w.dataset("/ndo/dc_gain", std::vector<double>(r.ndo->dc_gain.data(), r.ndo->dc_gain.data() + 9), "1", "DC gain -C A^-1 B, column-major 3x3");
  }
  auto put3 = [&](const std::string& name, const std::array<sim::WindowStats, 3>& a, bool rms, const std::string& units, const std::string& ln) {
    w.dataset("/summary/" + name, {rms ? a[0].rms : a[0].max, rms ? a[1].rms : a[1].max, rms ? a[2].rms : a[2].max}, units, ln);
  };
  put3("tracking_rms", m.tracking, true, "rad", "RMS attitude tracking error phi, theta, psi from the first fault onset");
  put3("tracking_max", m.tracking, false, "rad", "max attitude tracking error phi, theta, psi from the first fault onset");
  put3("gyro_fault_est_rms", m.gyro_estimate, true, "rad/s", "RMS gyro-fault estimation error p, q, r from 3 s after onset");
  put3("actuator_fault_est_rms", m.actuator_estimate, true, "rad", "RMS actuator-fault estimation error e, a, r, 5 s after onset until icing");
  w.dataset("/summary/actuator_fault_rms", {m.actuator_fault_rms[0], m.actuator_fault_rms[1], m.actuator_fault_rms[2]}, "rad", "RMS of the true actuator fault over the same windows");
  w.dataset("/summary/max_surface", {m.max_surface[0], m.max_surface[1], m.max_surface[2]}, "rad", "max |applied deflection| e, a, r");
  // The online run metrics (identical to a campaign's /runs row for the same run).
  const auto vals = metric_values(r);
  for (int i = 0; i < kMetricCount; ++i) {
    const auto& f = metric_fields()[static_cast<std::size_t>(i)];
    w.dataset(std::string("/metrics/") + f.name, {vals[static_cast<std::size_t>(i)]}, f.units, f.long_name);
  }
  w.commit();
}

}  // namespace ftcmc::sim
