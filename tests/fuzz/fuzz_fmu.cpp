// What ftcmc reads of an FMU before it loads its binary: the archive (libzip, entry names that must
// stay inside the unpacked folder) and modelDescription.xml (pugixml and the FMI 2.0 rules). Any
// bytes end in InputError or a description; nothing is written outside the scratch folder.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "control/fmu.h"
#include "fuzz_common.h"
#include "io/zip_archive.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fs = std::filesystem;
  if (size == 0) return 0;
  const std::string dir = ftcmc::fuzz::scratch("-fmu");
  std::error_code ec;
  if (data[0] & 1) {  // the bytes after the first as a description
    const std::string xml(reinterpret_cast<const char*>(data + 1), size - 1);
    ftcmc::fuzz::expect_clean([&] { (void)ftcmc::control::fmu::parse_description(xml, "fuzz.xml"); });
    return 0;
  }
  const std::string archive = dir + ".fmu";
  ftcmc::fuzz::write_file(archive, data + 1, size - 1);
  fs::remove_all(dir, ec);
  fs::create_directories(dir, ec);
  const std::string inner = dir + "/inner";
  fs::create_directories(inner, ec);
  ftcmc::fuzz::expect_clean([&] {
    ftcmc::io::extract_zip(archive, inner);
    // Nothing lands beside the folder it was unpacked into.
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.path().filename() != "inner") std::abort();
    std::ifstream in(inner + "/modelDescription.xml", std::ios::binary);
    if (!in) return;
    std::ostringstream text;
    text << in.rdbuf();
    (void)ftcmc::control::fmu::parse_description(text.str(), "fuzz.fmu:modelDescription.xml");
  });
  fs::remove_all(dir, ec);
  fs::remove(archive, ec);
  return 0;
}
