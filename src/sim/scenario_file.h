#pragma once
// Scenario files (INI): aircraft and overrides, trim, rates, reference, faults, icing, sensors,
// controller, wind and seeds. Every key is checked; errors name file, line and key.
#include <optional>
#include <set>
#include <string>

#include "model/aircraft_file.h"
#include "io/ini.h"
#include "sim/closed_loop.h"

namespace ftcmc::sim {

struct LoadedScenario {
  sim::Scenario scenario;
  std::string text;  ///< the file as read, overrides appended as comments (for provenance)
  std::string path;
};

/// Reads a scenario by shipped name (campaigns/scenarios/NAME.ini) or path, applies --set overrides
/// (section.key=value), validates it, and loads the aircraft it names.
LoadedScenario load_scenario(const std::string& name_or_path, const io::Overrides& overrides = {});
/// `asked`, if given, receives every key the reader asked for (for the tests of the key definitions).
sim::Scenario read_scenario(const io::IniDoc& doc, const std::string& base_dir, model::SourceCache* cache = nullptr,
                            std::set<std::string>* asked = nullptr);

/// Runs the law's registry check (ControllerInfo::check) on a scenario that flies it; an
/// InputError blames the first of the law's keys the file writes, else simulation.control_rate.
void check_law_settings(const control::ControllerInfo& law, const sim::Scenario& s, io::IniReader& r);

/// The units of a scenario key, from the definitions beside the reader: "m/s" for trim.airspeed,
/// "deg" for faults.elevator.bias_deg, "kg" for aircraft.mass (an aircraft key), "" for words and
/// flags; nullopt for a key that is not defined.
std::optional<std::string> scenario_key_units(const std::string& key);
/// The patterns of those definitions ('*' for one word), for the tests.
std::vector<std::string> scenario_key_patterns();
/// A run's history is held in memory: a log that would exceed this is refused up front.
constexpr std::size_t kMaxHistoryBytes = std::size_t{1} << 30;
/// Refuses (on simulation.duration, or on rate_key if only that is set) a history above max_bytes,
/// stored with bytes_per_value per sample and channel.
void check_history_size(const sim::Scenario& s, std::size_t max_bytes, std::size_t bytes_per_value, io::IniReader& r,
                        const std::string& rate_key);

/// The scenario file a name or path refers to (shipped name: campaigns/scenarios/NAME.ini).
std::string resolve_scenario(const std::string& name_or_path);

}  // namespace ftcmc::sim
