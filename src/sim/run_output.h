#pragma once
// The HDF5 file of one closed-loop run (simulate SCENARIO, replay): /timeseries, /ndo, /summary
// (the paper scenario's windowed metrics, sim/metrics.h) and /metrics (the online run metrics, as in a campaign's /runs).
#include <map>
#include <string>

#include "sim/closed_loop.h"
#include "sim/metrics.h"

namespace ftcmc::sim {

void write_run_h5(const std::string& out, const sim::ClosedLoopResult& r, const sim::RunMetrics& m,
                  const std::map<std::string, std::string>& attrs);

}  // namespace ftcmc::sim
