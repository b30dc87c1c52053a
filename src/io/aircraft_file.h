#pragma once
// Aircraft parameter files (INI): reading, validation, and the icing k' table.
#include <string>
#include <utility>
#include <vector>

#include "io/ini.h"
#include "model/aircraft.h"

namespace ftcmc::io {

using Overrides = std::vector<std::pair<std::string, std::string>>;

/// Reads an aircraft by shipped name or path, applies overrides ("aircraft.mass" = "31.5"; any key of
/// the file, written section.key), validates everything, and loads the icing factors.
model::AircraftParams load_aircraft(const std::string& name_or_path, const Overrides& overrides = {});

/// Reads a parsed aircraft document; icing CSV paths resolve against base_dir, then the data folder.
model::AircraftParams read_aircraft(const IniDoc& doc, const std::string& base_dir);

/// Fills the k' column of one icing set from the CSV (UIUC names, see model/icing.h).
model::AeroCoeffs read_icing_kprime(const std::string& csv_path, model::IcingSet set);

}  // namespace ftcmc::io
