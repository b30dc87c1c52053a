#pragma once
// A campaign file's summary for people and programs: the terminal's table, or JSON.
#include <string>

#include "store/summary.h"

namespace ftcmc::campaign {

/// The summary as text (what the file is, failure rates with their intervals, quantiles, paired
/// comparisons; a search's result without rates) or JSON.
std::string format_summary(const CampaignSummary& s, bool json);

}  // namespace ftcmc::campaign
