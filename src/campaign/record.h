#pragma once
// The result of one (run, variant): what the campaign stores in /runs and, if retained, /timeseries.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/closed_loop.h"

namespace ftcmc::campaign {

struct MetricField {
  const char* name;
  const char* units;
  const char* long_name;
};
constexpr int kMetricCount = 25;
const std::array<MetricField, kMetricCount>& metric_fields();
std::array<double, kMetricCount> metric_values(const sim::RunMetricsOnline& m);
/// A hash of the record layout: the metric names and units, the status names and the history
/// channels. A journal or file written by a build with another layout carries another hash.
std::uint64_t record_schema_hash();

struct RunRecord {
  std::uint32_t run = 0;
  std::uint32_t variant = 0;  ///< index into the campaign's variant list
  std::int32_t status = 0;    ///< sim::RunStatus
  double t_fail = 0;          ///< NaN when ok
  std::string reason;
  std::vector<double> inputs;  ///< one per dispersed key, as applied (word choices: their index)
  std::array<double, kMetricCount> metrics{};
  std::uint32_t samples = 0;   ///< history length (0 = not kept)
  std::vector<float> history;  ///< samples x channels, row-major
};

}  // namespace ftcmc::campaign
