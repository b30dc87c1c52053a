#pragma once
// Tracking and estimation metrics of one closed-loop run, from its logged time history.
#include <array>

#include "sim/closed_loop.h"
#include "sim/timeseries.h"

namespace ftcmc::sim {

struct WindowStats {
  double from_s = 0, to_s = 0;  ///< the window measured
  double rms = 0, max = 0;      ///< of the error [rad or rad/s]
  int samples = 0;
};

struct RunMetrics {
  std::array<WindowStats, 3> tracking;       ///< phi, theta, psi: true attitude minus reference, from the first fault onset
  std::array<WindowStats, 3> gyro_estimate;  ///< p, q, r: f_hat - f_s, from 3 s after that axis's onset
  std::array<WindowStats, 3> actuator_estimate;  ///< e, a, r: delta_hat - delta_fa, 5 s after onset until icing
  std::array<double, 3> actuator_fault_rms{};    ///< RMS of the true delta_fa over the same windows
  std::array<double, 3> max_surface{};           ///< max |applied deflection| over the run [rad]
};

/// Windows as docs/controller.md defines them (from the first onset; estimation errors settle first); a window with no samples has samples = 0.
RunMetrics compute_metrics(const TimeSeries& ts, const Scenario& s);

}  // namespace ftcmc::sim
