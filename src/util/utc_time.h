#pragma once
// The current UTC time as ISO 8601 text, for provenance in output files (never used by a model).
#include <ctime>
#include <string>

namespace ftcmc {

inline std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

}  // namespace ftcmc
