#include "store/record.h"

#include "util/hash.h"

namespace ftcmc::campaign {

}  // namespace ftcmc::campaign

namespace ftcmc::campaign {

std::uint64_t record_schema_hash() {
  // "estimates:nan": an estimate a law does not make is NaN, where records of earlier builds hold 0
  // (and an "error" equal to the fault); they must not resume or merge with these.
  std::string s = "estimates:nan,metrics:";
  for (const auto& f : metric_fields()) s.append(f.name).append("[").append(f.units).append("],");
  s += "status:";
  for (int i = 0; i < sim::kRunStatusCount; ++i) s.append(sim::status_name(static_cast<sim::RunStatus>(i))).append(",");
  s += "channels:";
  for (const auto& c : sim::closed_loop_channels()) s.append(c.name).append(",");
  return fnv1a64(s.data(), s.size());
}

}  // namespace ftcmc::campaign
