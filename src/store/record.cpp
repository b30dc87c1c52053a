#include "store/record.h"

#include <cstdio>
#include <cstring>

#include "util/hash.h"

namespace ftcmc::campaign {

namespace {
std::uint64_t schema_hash(bool with_added) {
  // "estimates:nan": an estimate a law does not make is NaN, where records of earlier builds hold 0
  // (and an "error" equal to the fault); they must not resume or merge with these.
  std::string s = "estimates:nan,metrics:";
  for (const auto& f : metric_fields())
    if (with_added || !metric_added_since(f.name)) s.append(f.name).append("[").append(f.units).append("],");
  s += "status:";
  for (int i = 0; i < sim::kRunStatusCount; ++i) s.append(sim::status_name(static_cast<sim::RunStatus>(i))).append(",");
  s += "channels:";
  for (const auto& c : sim::closed_loop_channels()) s.append(c.name).append(",");
  return fnv1a64(s.data(), s.size());
}

std::string hex(std::uint64_t h) {
  char b[20];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}
}  // namespace

std::uint64_t record_schema_hash() { return schema_hash(true); }
std::uint64_t previous_record_schema_hash() { return schema_hash(false); }

bool metric_added_since(const std::string& name) { return name == "recovered" || name == "time_outside"; }

bool schema_hash_readable(const std::string& h) { return h == hex(record_schema_hash()) || h == hex(previous_record_schema_hash()); }
bool schema_predates_added_metrics(const std::string& h) { return h == hex(previous_record_schema_hash()); }

}  // namespace ftcmc::campaign
