#include "store/record.h"

#include "io/hdf5_file.h"
#include "store/file_facts.h"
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

}  // namespace

std::uint64_t record_schema_hash() { return schema_hash(true); }
std::uint64_t previous_record_schema_hash() { return schema_hash(false); }

bool metric_added_since(const std::string& name) { return name == "recovered" || name == "time_outside"; }

std::string record_schema_hex() { return hash_text(record_schema_hash()); }

bool schema_hash_readable(const std::string& h) { return h == hash_text(record_schema_hash()) || h == hash_text(previous_record_schema_hash()); }

bool file_predates_added_metrics(const io::H5Reader& f) {
  return f.attribute_if("/", "schema_hash").value_or("") == hash_text(previous_record_schema_hash());
}

}  // namespace ftcmc::campaign
