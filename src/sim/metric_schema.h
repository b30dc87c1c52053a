#pragma once
// The metric schema of a run, defined once: the names, units and long names of the values every
// campaign row, run file and journal record carries, in their order.
#include <array>
#include <string>
#include <string_view>

#include "sim/closed_loop.h"

namespace ftcmc::sim {

struct MetricField {
  const char* name;
  const char* units;
  const char* long_name;
};
constexpr int kMetricCount = 33;
const std::array<MetricField, kMetricCount>& metric_fields();
/// A run's row: its online metrics (wall_time as measured), the time reached and the trim.
std::array<double, kMetricCount> metric_values(const ClosedLoopResult& r);
/// Index of a metric by name, -1 if there is none.
int metric_index(std::string_view name);
/// The margins, "safety_margin, margin_attitude, ...": what --margin accepts, for its messages.
std::string margin_names();
/// Index of the measured wall time: the one metric that differs between repeats of a run.
inline constexpr int kWallTimeMetric = 21;

}  // namespace ftcmc::sim
