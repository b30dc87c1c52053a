#pragma once
// The campaign file's layout (format version 1), named once: every path the writer creates and every
// reader opens (summary, replay, merge, resume, sensitivity, the searches) is one of these.
// docs/campaign.md ("HDF5 layout") describes each.
#include <string>

namespace ftcmc::campaign::layout {

// One row per (run, variant), in run then variant order; a column per field.
inline const std::string kRuns = "/runs";
inline const std::string kRunsPrefix = "/runs/";  ///< + a metric, a dispersed key or a search's column
inline const std::string kRun = "/runs/run";
inline const std::string kVariant = "/runs/variant";
inline const std::string kVariantName = "/runs/variant_name";
inline const std::string kSeed = "/runs/seed";
inline const std::string kStatus = "/runs/status";
inline const std::string kStatusName = "/runs/status_name";
inline const std::string kTFail = "/runs/t_fail";
inline const std::string kReason = "/runs/reason";
inline const std::string kSaltelliSample = "/runs/saltelli_sample";
inline const std::string kSaltelliBlock = "/runs/saltelli_block";
/// 1 where the run's inputs pass a model's data range (campaign/validity.h); only in a file whose
/// design reaches past one, with the root attribute `validity` saying which and how often.
inline const std::string kBeyondValidity = "/runs/beyond_validity";

// The retained histories: a table per channel, a row per history, and the rows' index.
inline const std::string kTimeseries = "/timeseries";
inline const std::string kTimeseriesPrefix = "/timeseries/";  ///< + a channel's name
inline const std::string kIndexRun = "/timeseries/index_run";
inline const std::string kIndexVariant = "/timeseries/index_variant";
inline const std::string kLength = "/timeseries/length";
inline const std::string kChannelNames = "/timeseries/channel_names";
inline const std::string kChannelUnits = "/timeseries/channel_units";

// The statistics of the rows (store/summary.h).
inline const std::string kSummary = "/summary";
inline const std::string kSummaryVariants = "/summary/variants";

}  // namespace ftcmc::campaign::layout
