#include "sim/metric_schema.h"

namespace ftcmc::sim {

const std::array<MetricField, kMetricCount>& metric_fields() {
  static const std::array<MetricField, kMetricCount> f = [] {
    std::array<MetricField, kMetricCount> a{};
    for (int i = 0; i < kMetricCount; ++i) a[static_cast<std::size_t>(i)] = kMetrics[i];
    return a;
  }();
  return f;
}

std::array<double, kMetricCount> metric_values(const ClosedLoopResult& r) {
  std::array<double, kMetricCount> v{};
  for (int i = 0; i < kMetricCount; ++i) v[static_cast<std::size_t>(i)] = kMetrics[i].value(r);
  return v;
}

std::string margin_names() {
  std::string s = "safety_margin";
  for (const auto& f : metric_fields())
    if (std::string_view(f.name).rfind("margin_", 0) == 0) s.append(", ").append(f.name);
  return s;
}

}  // namespace ftcmc::sim
