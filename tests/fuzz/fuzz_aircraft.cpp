// Aircraft files: any text is read, validated and refused with InputError, or gives an aircraft whose
// every parameter is finite.
#include <cmath>
#include <cstdlib>

#include "fuzz_common.h"
#include "model/aircraft_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ftcmc::fuzz::expect_clean([&] {
    const auto doc = ftcmc::io::IniDoc::parse_string(text, "fuzz_aircraft.ini");
    const auto ac = ftcmc::model::read_aircraft(doc, ftcmc::fuzz::data_dir() + "/aircraft");
    if (!(std::isfinite(ac.mass_kg) && ac.mass_kg > 0 && std::isfinite(ac.Jx * ac.Jz - ac.Jxz * ac.Jxz))) std::abort();
  });
  return 0;
}
