#include "campaign/replay.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "campaign/runner.h"
#include "campaign/campaign_file.h"
#include "campaign/output.h"
#include "io/hdf5_file.h"
#include "util/error.h"
#include "util/hash.h"

namespace ftcmc::campaign {

namespace {
std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }
}  // namespace

ReplayResult replay_run(const std::string& file, long k, const std::optional<std::string>& variant) {
  namespace fs = std::filesystem;
  const io::H5Reader f(file);
  const auto version = f.attribute_if("/", "format_version");
  if (!version || !f.has("/runs/run") || !f.attribute_if("/", "campaign_effective"))
    throw InputError(file, 0, "", "not an ftcmc campaign output (no format_version, /runs or stored campaign)");
  if (*version != campaign::kCampaignFormatVersion)
    throw InputError(file, 0, "", "campaign file format version '" + escaped_excerpt(*version) + "'; this ftcmc reads version " +
                                      campaign::kCampaignFormatVersion);
  (void)campaign::read_summary(file);  // every index, length and enum of /runs checked before a row is looked up
  const std::string effective = f.attribute("/", "campaign_effective"), scenario_text = f.attribute("/", "scenario_text");
  {  // The stored texts are what was flown only if they still hash to the campaign's hash.
    const std::string hashed = effective + "\n--scenario--\n" + scenario_text;
    char h[20];
    std::snprintf(h, sizeof h, "%016llx", static_cast<unsigned long long>(fnv1a64(hashed.data(), hashed.size())));
    if (f.attribute("/", "hash") != h)
      throw InputError(file, 0, "", "its stored campaign and scenario texts do not match its hash: the file was edited or damaged");
  }
  // Rebuild the campaign from the copies stored in the file alone.
  const auto tmp = fs::temp_directory_path() / ("ftcmc-replay-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::create_directories(tmp, ec);
  if (ec) throw IoError("cannot create " + tmp.string() + ": " + ec.message());
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(p, ec);
    }
  } cleanup{tmp};
  auto dump = [&](const std::string& name, const std::string& attr) {
    const std::string path = (tmp / name).string();
    std::ofstream(path) << f.attribute("/", attr);
    return path;
  };
  const std::string scen = dump("scenario.ini", "scenario_text");
  const std::string ac = dump("aircraft.ini", "aircraft_text");
  const std::string kp = dump("kprime.csv", "kprime_text");
  io::IniDoc doc = io::IniDoc::parse_string(effective, file + ":campaign_effective");
  doc.set("campaign.scenario", scen, file + ":campaign_effective");
  doc.set("aircraft.file", ac, file + ":campaign_effective");
  doc.set("aircraft.icing.kprime_file", kp, file + ":campaign_effective");
  model::SourceCache cache;
  const CampaignSpec c = campaign::read_campaign(doc, tmp.string(), &cache);
  if (k < 0 || k >= c.runs) throw InputError(file, 0, "--run", "run " + std::to_string(k) + " is outside 0.." + std::to_string(c.runs - 1));
  std::uint32_t vi = 0;
  if (variant) {
    bool found = false;
    for (std::uint32_t i = 0; i < c.variants.size(); ++i)
      if (*variant == sim::variant_name(c.variants[i])) vi = i, found = true;
    if (!found) throw InputError(file, 0, "--variant", "'" + escaped_excerpt(*variant) + "' is not a variant of this campaign");
  }

  ReplayResult res;
  res.run = k;
  res.variant = sim::variant_name(c.variants[vi]);
  res.scenario_text = scenario_text;
  const DesignSampler sampler = campaign_sampler(c);
  res.record = simulate_run(c, sampler, static_cast<std::uint64_t>(k), vi, cache, true, &res.full, /*full_rate=*/true);
  if (res.record.status != static_cast<std::int32_t>(sim::RunStatus::InvalidInput))
    res.scenario = campaign::campaign_scenario(c, run_overrides(c, sampler.point(static_cast<std::uint64_t>(k))), c.variants[vi],
                                         static_cast<std::uint64_t>(k), &cache);

  // The file's row for (k, variant), compared input by input and metric by metric.
  const auto runs = f.ints("/runs/run"), vars = f.ints("/runs/variant");
  if (vars.size() != runs.size()) throw InputError(file, 0, "", "/runs/run and /runs/variant differ in length");
  std::size_t row = runs.size();
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (runs[i] == k && vars[i] == static_cast<std::int64_t>(vi)) row = i;
  if (row == runs.size()) return res;
  res.row_found = true;
  auto value = [&](const std::string& col) {
    double v = 0;
    f.read_doubles(col, row, 1, &v);
    return v;
  };
  for (std::size_t j = 0; j < c.dispersions.size(); ++j) {
    const double a = value("/runs/" + c.dispersions[j].key), b = res.record.inputs[j];
    if (!same(a, b)) res.differences.push_back("input " + c.dispersions[j].key + ": file " + num(a) + ", replay " + num(b));
  }
  for (int i = 0; i < kMetricCount; ++i) {
    const auto& fld = metric_fields()[static_cast<std::size_t>(i)];
    if (std::string(fld.name) == "wall_time") continue;  // measured, not simulated
    const double a = value(std::string("/runs/") + fld.name), b = res.record.metrics[static_cast<std::size_t>(i)];
    if (!same(a, b)) res.differences.push_back(std::string(fld.name) + ": file " + num(a) + ", replay " + num(b));
  }
  const double st = value("/runs/status");
  if (st != res.record.status)
    res.differences.push_back("status: file " + num(st) + ", replay " + sim::status_name(static_cast<sim::RunStatus>(res.record.status)));
  return res;
}

}  // namespace ftcmc::campaign
