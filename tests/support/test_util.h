#pragma once
#include <string>

#include "model/aircraft_file.h"

namespace ftcmc::test {

inline std::string data_dir() { return FTCMC_TEST_DATA_DIR; }
inline model::AircraftParams aircraft(const std::string& name) {
  return model::load_aircraft(data_dir() + "/aircraft/" + name + ".ini");
}

}  // namespace ftcmc::test
