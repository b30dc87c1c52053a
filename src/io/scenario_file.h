#pragma once
// Scenario files (INI): aircraft and overrides, trim, rates, reference, faults, icing, sensors,
// controller, wind and seeds. Every key is checked; errors name file, line and key.
#include <string>

#include "io/aircraft_file.h"
#include "io/ini.h"
#include "sim/closed_loop.h"

namespace ftcmc::io {

struct LoadedScenario {
  sim::Scenario scenario;
  std::string text;  ///< the file as read, overrides appended as comments (for provenance)
  std::string path;
};

/// Reads a scenario by shipped name (campaigns/scenarios/NAME.ini) or path, applies --set overrides
/// (section.key=value), validates it, and loads the aircraft it names.
LoadedScenario load_scenario(const std::string& name_or_path, const Overrides& overrides = {});
sim::Scenario read_scenario(const IniDoc& doc, const std::string& base_dir, SourceCache* cache = nullptr);
/// The scenario file a name or path refers to (shipped name: campaigns/scenarios/NAME.ini).
std::string resolve_scenario(const std::string& name_or_path);

}  // namespace ftcmc::io
