#include "post/replay.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "run/runner.h"
#include "store/stored.h"
#include "campaign/campaign_file.h"
#include "campaign/model.h"
#include "store/output.h"
#include "io/hdf5_file.h"
#include "util/error.h"
#include "util/hash.h"
#include "store/layout.h"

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
  const io::H5Reader f(file);
  const bool predates = file_predates_added_metrics(f);
  StoredCampaign stored(f);
  const CampaignSummary summary = read_summary(file);  // every index, length and enum checked before a row is looked up
  const CampaignSpec& c = stored.spec();
  if (k < 0 || k >= c.runs) throw InputError(file, 0, "--run", "run " + std::to_string(k) + " is outside 0.." + std::to_string(c.runs - 1));
  std::uint32_t vi = 0;
  if (variant) {
    bool found = false;
    for (std::uint32_t i = 0; i < c.variants.size(); ++i)
      if (*variant == c.variants[i]) vi = i, found = true;
    if (!found) throw InputError(file, 0, "--variant", "'" + escaped_excerpt(*variant) + "' is not a variant of this campaign");
  }

  ReplayResult res;
  res.run = k;
  res.variant = c.variants[vi];
  // The file's row for (k, variant).
  const auto runs = f.ints(layout::kRun), vars = f.ints(layout::kVariant);
  if (vars.size() != runs.size()) throw InputError(file, 0, "", "/runs/run and /runs/variant differ in length");
  std::size_t row = runs.size();
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (runs[i] == k && vars[i] == static_cast<std::int64_t>(vi)) row = i;
  if (row == runs.size()) {
    // Nothing to compare with: replay checks a row, it does not fly runs the file does not hold.
    std::string holds = summary.kind + " holding " +
                        (c.design == Design::Points ? std::to_string(summary.rows) + " evaluations"
                                                    : runs_text(summary.run_begin, summary.run_end));
    if (!summary.complete) holds += ", partial (" + std::to_string(summary.rows) + " rows)";
    throw InputError(file, 0, "--run", "has no row for run " + std::to_string(k) + " and variant " + res.variant + ": it is a " + holds +
                                           (c.design == Design::Points ? "" : "; replay it from the file that holds it (the shard, or the merged file)"));
  }
  auto value = [&](const std::string& col) {
    double v = 0;
    f.read_doubles(col, row, 1, &v);
    return v;
  };
  // The design point: from the design, or for a search's points from the row itself.
  std::vector<double> u;
  if (c.design == Design::Points) {
    for (const auto& d : c.dispersions) {
      const double x = value(layout::kRunsPrefix + coordinate_column(d.key));
      if (!(x >= 0 && x < 1)) throw InputError(file, 0, "", layout::kRunsPrefix + coordinate_column(d.key) + " of run " + std::to_string(k) + " is outside [0, 1)");
      u.push_back(x);
    }
  } else {
    u = campaign_sampler(c).point(static_cast<std::uint64_t>(k));
  }
  res.scenario_text = run_scenario_text(c, run_overrides(c, u));
  res.aircraft_text = f.attribute("/", "aircraft_text");
  res.kprime_text = f.attribute("/", "kprime_text");
  res.file_math = f.attribute_if("/", "math").value_or("");
  RunRequest req{static_cast<std::uint64_t>(k), vi};
  req.keep_history = true;
  req.full_rate = true;
  req.full = &res.full;
  res.record = simulate_point(c, u, req);
  if (res.record.status != static_cast<std::int32_t>(sim::RunStatus::InvalidInput))
    res.scenario = c.model->scenario(c.dispersions, u, static_cast<std::uint64_t>(k), vi);

  res.row_found = true;
  for (std::size_t j = 0; j < c.dispersions.size(); ++j) {
    const double a = value(layout::kRunsPrefix + c.dispersions[j].key), b = res.record.inputs[j];
    if (!same(a, b)) res.differences.push_back("input " + c.dispersions[j].key + ": file " + num(a) + ", replay " + num(b));
  }
  for (int i = 0; i < kMetricCount; ++i) {
    const auto& fld = metric_fields()[static_cast<std::size_t>(i)];
    if (std::string(fld.name) == "wall_time") continue;  // measured, not simulated
    if (predates && metric_added_since(fld.name)) continue;  // the previous build's file did not measure it
    const double a = value(layout::kRunsPrefix + fld.name), b = res.record.metrics[static_cast<std::size_t>(i)];
    if (!same(a, b)) res.differences.push_back(std::string(fld.name) + ": file " + num(a) + ", replay " + num(b));
  }
  const double st = value(layout::kStatus);
  if (st != res.record.status)
    res.differences.push_back("status: file " + num(st) + ", replay " + sim::status_name(static_cast<sim::RunStatus>(res.record.status)));
  return res;
}

}  // namespace ftcmc::campaign
