#pragma once
// Shared by the fuzz targets: the shipped data folder, a scratch file per process, and the rule that
// bad input must end in InputError (a clean exit 2 in the CLI). Any other exception is a bug the
// fuzzer should report, so it aborts.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "util/error.h"

namespace ftcmc::fuzz {

inline std::string data_dir() {
  const char* d = std::getenv("FTCMC_DATA_DIR");
  return d ? d : FTCMC_FUZZ_DATA_DIR;
}

inline std::string scratch(const char* ext) { return "/tmp/ftcmc-fuzz-" + std::to_string(::getpid()) + ext; }

inline void write_file(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

inline void write_text(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::trunc) << text; }

/// Runs f; InputError is the expected answer to bad input, anything else aborts with its message.
template <class F>
void expect_clean(F&& f) {
  try {
    f();
  } catch (const InputError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: unexpected %s: %s\n", typeid(e).name(), e.what());
    std::abort();
  }
}

}  // namespace ftcmc::fuzz
