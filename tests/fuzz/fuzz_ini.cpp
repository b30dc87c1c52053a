// The INI parser behind every configuration file: no crash on any text, and what it accepts reads
// back unchanged from its effective text (the copy stored in every output file).
#include <cstdlib>

#include "fuzz_common.h"
#include "io/ini.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ftcmc::fuzz::expect_clean([&] {
    const auto doc = ftcmc::io::IniDoc::parse_string(text, "fuzz.ini");
    const auto back = ftcmc::io::IniDoc::parse_string(doc.effective_text(), "effective");
    if (back.entries().size() != doc.entries().size()) std::abort();
    for (const auto& e : doc.entries()) {
      const auto* b = back.find(e.key);
      if (!b || b->value != e.value) std::abort();
    }
  });
  return 0;
}
