// Scenario files: refused with InputError, or a scenario whose history fits the stated limit and
// whose RBF settings, read back through the law's own reader, stay within the kernel limit.
#include <cstdlib>

#include "control/settings.h"
#include "fuzz_common.h"
#include "sim/scenario_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  static ftcmc::model::SourceCache cache;
  ftcmc::fuzz::expect_clean([&] {
    const auto doc = ftcmc::io::IniDoc::parse_string(text, "fuzz_scenario.ini");
    const auto s = ftcmc::sim::read_scenario(doc, ftcmc::fuzz::data_dir() + "/scenarios", &cache);
    if (static_cast<double>(ftcmc::sim::history_samples(s)) * 41 * 8 > static_cast<double>(ftcmc::sim::kMaxHistoryBytes)) std::abort();
    ftcmc::io::IniReader r(doc);
    if (ftcmc::control::read_rbf(r).features() > ftcmc::control::kMaxRbfFeatures) std::abort();
  });
  return 0;
}
