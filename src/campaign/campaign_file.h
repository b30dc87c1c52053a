#pragma once
// Campaign files (INI): [campaign], [dispersions], [failure], [output]. Every dispersed key is checked
// against the scenario at the ends of its distribution's support, so a campaign that would draw an
// invalid value (LoE >= 1, an onset past the end) is refused before any run.
#include <string>

#include "campaign/spec.h"
#include "model/aircraft_file.h"

namespace ftcmc::campaign {

/// CLI overrides: --set section.key=value (campaign.*, dispersions.*, failure.*, output.* go to the
/// campaign; anything else is a scenario key set for every run), --runs, --seed.
struct CampaignOverrides {
  io::Overrides sets;
  long runs = -1;
  long long seed = -1;
};

campaign::CampaignSpec load_campaign(const std::string& name_or_path, const CampaignOverrides& ov = {},
                                     model::SourceCache* cache = nullptr);
/// Parses a campaign from text (the stored copy in an output file), resolving its scenario relative to
/// base_dir. `search_file`: the text is a search's (falsify, rare), which may have design = points.
campaign::CampaignSpec read_campaign(const io::IniDoc& doc, const std::string& base_dir, model::SourceCache* cache = nullptr,
                                     bool search_file = false);

/// The scenario text of a run as flown: the campaign's scenario with the overrides applied (INI text,
/// for the provenance of a replayed run's file).
std::string run_scenario_text(const campaign::CampaignSpec& c, const std::vector<campaign::ScenarioOverride>& ov);

/// The scenario of run k for variant vi at design point u, from the compiled campaign (c.model).
sim::Scenario campaign_scenario(const campaign::CampaignSpec& c, const std::vector<double>& u, std::uint32_t vi, std::uint64_t run);

}  // namespace ftcmc::campaign
