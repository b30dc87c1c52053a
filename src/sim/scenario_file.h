#pragma once
// Scenario files (INI): aircraft and overrides, trim, rates, reference, faults, icing, sensors,
// controller, wind and seeds. Every key is checked; errors name file, line and key.
//
// One table defines the scenario's keys (scenario_keys()): each key's pattern, units, whether it is
// structural (it shapes the run: its time grid, integrator, logging, which law flies, or it names a
// file) or parametric, and how its value is applied. Reading a file applies its entries to a draft
// and then finalizes it (the checks and derivations that span keys); a campaign compiles each
// dispersed key into a KeySetter once and, per run, sets drawn values on a copy of the draft and
// finalizes it: no text is parsed per run, and both paths apply a value by the same code. The
// aircraft's keys (aircraft.*) and the laws' settings belong to their readers: their setters hand
// the value to those readers, over the entries parsed once.
#include <memory>
#include <array>
#include <optional>
#include <set>
#include <string>
#include <vector>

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
/// A parsed scenario file: read_scenario_draft, then finalize_scenario.
sim::Scenario read_scenario(const io::IniDoc& doc, const std::string& base_dir, model::SourceCache* cache = nullptr);

// ---- the keys ------------------------------------------------------------------------------------

enum class KeyKind {
  Structural,  ///< shapes the run (time grid, integrator, logging, the law that flies) or names a file
  Parametric,  ///< a value of the run's model, faults, sensors, reference or criteria
};
struct ScenarioKeyInfo {
  std::string pattern;  ///< "faults.*.loe": '*' stands for one of `words`
  std::vector<std::string> words;
  std::string units;    ///< "" for words, flags and free text
  KeyKind kind = KeyKind::Parametric;
};
/// The scenario's own keys, in the order docs/scenario-file.md lists them (the aircraft's keys are
/// aircraft.<key of the aircraft file>, model::aircraft_key_units; the laws' are theirs,
/// control::ControllerInfo::key_units).
const std::vector<ScenarioKeyInfo>& scenario_keys();
/// A key's kind: a scenario key's from the table; aircraft.file, aircraft.icing.kprime_file and the
/// aircraft keys that choose its equations (aircraft.propulsion.model, aircraft.aero.drag_model) are
/// structural, every other aircraft key parametric; a law's key is structural if a registered law
/// lists it in ControllerInfo::structural_keys; nullopt for a key that is not defined.
std::optional<KeyKind> scenario_key_kind(const std::string& key);

/// The units of a scenario key, from the definitions: "m/s" for trim.airspeed, "deg" for
/// faults.elevator.bias_deg, "kg" for aircraft.mass (an aircraft key), "" for words and flags;
/// nullopt for a key that is not defined.
std::optional<std::string> scenario_key_units(const std::string& key);

// ---- drafts and setters --------------------------------------------------------------------------

struct ScenarioSources;  // what a draft was read from: the file's entries, the aircraft's, the laws'

/// The scenario as its keys set it, before finalize_scenario: the values the keys wrote, and what the
/// checks and derivations that span keys need to know (which keys were written, the scales that
/// multiply other values). Cheap to copy: what it was read from is shared.
struct ScenarioDraft {
  Scenario s;
  double kprime_scale = 1, gust_scale = 1;
  bool log_rate_set = false, log_max_samples_set = false, pitot_onset_set = false;
  /// faults.<surface|gyro>.mode as its index (-1: not written, every written family acts).
  std::array<int, 3> surface_mode{-1, -1, -1}, gyro_mode{-1, -1, -1};
  std::vector<io::IniEntry> aircraft_set, law_set;  ///< values of aircraft and law keys set on this draft
  std::shared_ptr<const ScenarioSources> sources;
};

/// Reads a scenario file into a draft: every entry applied, unknown keys and bad values refused
/// (InputError with file, line and key). `cache` serves the aircraft and k' files.
ScenarioDraft read_scenario_draft(const io::IniDoc& doc, const std::string& base_dir, model::SourceCache* cache = nullptr);
/// The scenario of a draft: the checks that span keys (onsets within the run, windows, the log's size,
/// the laws' settings at the control period), the aircraft and the laws read again if a value of
/// theirs was set, and the scales applied. InputError names the key.
Scenario finalize_scenario(const ScenarioDraft& d);

/// A key compiled once: sets a value on a draft as the file's entry would have.
class KeySetter {
 public:
  /// Throws InputError (naming `key`) for a key that is not defined.
  explicit KeySetter(const std::string& key);
  const std::string& key() const { return key_; }
  KeyKind kind() const { return kind_; }
  /// A number (a drawn value; no text is parsed for a scenario key), or a word (a drawn choice).
  void set(ScenarioDraft& d, double value) const;
  void set(ScenarioDraft& d, const std::string& word) const;

 private:
  void set_value(ScenarioDraft& d, const io::KeyValue& v) const;
  std::string key_;
  KeyKind kind_ = KeyKind::Parametric;
  int owner_ = 0;  // 0 scenario, 1 aircraft, 2 law
  int def_ = -1, word_ = -1;
};

/// The mode key a fault key belongs to and the mode under which it acts:
/// "faults.aileron.stuck_onset" -> {"faults.aileron.mode", "stuck"}; nullopt for any other key.
std::optional<std::pair<std::string, std::string>> fault_mode_gate(const std::string& key);
/// The key that makes a fault mode's family ("faults.aileron.mode", "stuck" -> faults.aileron.stuck_onset)
/// and whether the draft writes that family (before finalize, whatever a written mode keeps); nullopt
/// for mode none or a key that is no surface or gyro mode.
struct FaultFamilyKey {
  std::string key;
  bool written = false;
};
std::optional<FaultFamilyKey> fault_mode_family(const ScenarioDraft& d, const std::string& mode_key, const std::string& mode);

// ---- checks shared with the campaign reader ------------------------------------------------------

/// Runs the law's own settings check (its setup's problem at the scenario's period) on a scenario
/// that flies it; an InputError blames the first of the law's keys the file writes, else
/// simulation.control_rate.
void check_law_settings(const control::ControllerInfo& law, const sim::Scenario& s, io::IniReader& r);

/// A run's history is held in memory: a log that would exceed this is refused up front.
constexpr std::size_t kMaxHistoryBytes = std::size_t{1} << 30;
/// Why a history above max_bytes (bytes_per_value per sample and channel) is refused, naming
/// rate_key as the rate to lower; nullopt if it fits.
std::optional<std::string> history_size_problem(const sim::Scenario& s, std::size_t max_bytes, std::size_t bytes_per_value,
                                                const std::string& rate_key);
/// Refuses (on simulation.duration, or on rate_key if only that is set) a history above max_bytes.
void check_history_size(const sim::Scenario& s, std::size_t max_bytes, std::size_t bytes_per_value, io::IniReader& r,
                        const std::string& rate_key);

/// The scenario file a name or path refers to (shipped name: campaigns/scenarios/NAME.ini).
std::string resolve_scenario(const std::string& name_or_path);

}  // namespace ftcmc::sim
