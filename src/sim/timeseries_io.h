#pragma once
// Input tables (CSV) and time-history output (HDF5 /timeseries, or CSV).
#include <map>
#include <string>

#include "sim/open_loop.h"
#include "sim/timeseries.h"

namespace ftcmc::sim {

/// CSV with header "t,delta_e,delta_a,delta_r,delta_t" ('#' lines ignored), times strictly increasing.
/// Throws InputError with file, line and column. Values are not range-checked here: the table may
/// hold offsets from trim (see check_input_table).
sim::InputTable read_input_table(const std::string& path);

/// Adds base to every row (for tables of offsets from trim), then checks the throttle is in [0, 1].
void offset_and_check_input_table(sim::InputTable& table, const model::Controls& base, const std::string& path);

/// Writes /timeseries/<channel> datasets and string attributes on the root, atomically.
void write_timeseries_h5(const std::string& path, const sim::TimeSeries& ts,
                         const std::map<std::string, std::string>& root_attributes);

/// Writes the same table as CSV (header = channel names), atomically.
void write_timeseries_csv(const std::string& path, const sim::TimeSeries& ts);

}  // namespace ftcmc::sim
