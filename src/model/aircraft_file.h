#pragma once
// Aircraft parameter files (INI): reading, validation, and the icing k' table.
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "io/ini.h"
#include "model/aircraft.h"

namespace ftcmc::model {

using io::Overrides;
using io::IniDoc;

/// Parsed aircraft files and icing tables, kept across the many runs of a campaign (thread-safe).
class SourceCache {
 public:
  IniDoc aircraft(const std::string& path);
  model::AeroCoeffs kprime(const std::string& path, model::IcingSet set);
  std::string text(const std::string& path);

 private:
  std::mutex m_;
  std::map<std::string, IniDoc> docs_;
  std::map<std::pair<std::string, int>, model::AeroCoeffs> kprime_;
  std::map<std::string, std::string> texts_;
};

/// Reads an aircraft by shipped name or path, applies overrides ("aircraft.mass" = "31.5"; any key of
/// the file, written section.key), validates everything, and loads the icing factors.
model::AircraftParams load_aircraft(const std::string& name_or_path, const Overrides& overrides = {});

/// Reads a parsed aircraft document; icing CSV paths resolve against base_dir, then the data folder.
/// `asked`, if given, receives every key the reader asked for.
model::AircraftParams read_aircraft(const IniDoc& doc, const std::string& base_dir, SourceCache* cache = nullptr,
                                    std::set<std::string>* asked = nullptr);
/// The same with the k' tables given by `kprime` (csv path, set): a draft's, loaded once.
using KprimeLookup = std::function<model::AeroCoeffs(const std::string& csv_path, model::IcingSet set)>;
model::AircraftParams read_aircraft(const IniDoc& doc, const std::string& base_dir, const KprimeLookup& kprime,
                                    std::set<std::string>* asked = nullptr);

/// The units of an aircraft-file key ("aircraft.mass" -> "kg", "aero.C_m_q" -> "1"), from the
/// definitions beside the reader; nullopt for a key that is not defined.
std::optional<std::string> aircraft_key_units(const std::string& key);
/// Every aircraft-file key (section.key) with its units.
const std::map<std::string, std::string>& aircraft_keys();

/// Fills the k' column of one icing set from the CSV (UIUC names, see model/icing.h).
model::AeroCoeffs read_icing_kprime(const std::string& csv_path, model::IcingSet set);

}  // namespace ftcmc::model
