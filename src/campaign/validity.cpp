#include "campaign/validity.h"

#include <algorithm>
#include <cstdio>

#include "campaign/design.h"
#include "campaign/model.h"
#include "model/icing.h"
#include "util/error.h"

namespace ftcmc::campaign {

const std::vector<ValidityRange>& validity_ranges() {
  static const std::vector<ValidityRange> ranges = {
      {"icing severity eta_final x kprime_scale", "icing.eta_final*icing.kprime_scale", model::kIcingSeverityDataMax,
       "the k' icing model's data (Bragg et al., AIAA 2002-0813; the UIUC Twin Otter files warn not to exceed eta = 0.4)",
       [](const sim::Scenario& s) { return s.icing.eta_final * s.kprime_scale; }},
  };
  return ranges;
}

namespace {
std::string finding_line(const ValidityFinding& f) {
  char b[512];
  std::snprintf(b, sizeof b, "%s > %g in %.1f %% of the runs (%ld of %ld; up to %.3g): past %s; the model extrapolates there",
                f.range->name, f.range->limit, 100.0 * static_cast<double>(f.beyond) / static_cast<double>(std::max(f.runs, 1L)),
                f.beyond, f.runs, f.max_value, f.range->source);
  return b;
}
}  // namespace

std::string ValidityReport::text() const {
  std::string s;
  for (const auto& f : findings) s += finding_line(f) + "\n";
  return s;
}

ValidityReport check_validity(const CampaignSpec& c, long begin, long end) {
  ValidityReport r;
  r.run_begin = begin;
  if (c.design == Design::Points || !c.model) return r;
  const auto& ranges = validity_ranges();
  std::vector<ValidityFinding> all(ranges.size());
  for (std::size_t i = 0; i < ranges.size(); ++i) all[i].range = &ranges[i];
  const DesignSampler sampler(c.design, c.seed, c.dispersions.size(), static_cast<std::size_t>(c.runs));
  r.beyond.assign(static_cast<std::size_t>(std::max(0L, end - begin)), 0);
  for (long k = begin; k < end; ++k) {
    // The drawn values as set (no finalize: its checks and derivations do not touch these inputs). A
    // draw a setter refuses is an invalid_input row, not flown: not held against the ranges.
    sim::ScenarioDraft d;
    try {
      d = c.model->draft(c.dispersions, sampler.point(static_cast<std::uint64_t>(k)));
    } catch (const InputError&) {
      continue;
    }
    sim::Scenario s = d.s;
    s.kprime_scale = d.kprime_scale;
    ++r.runs;
    for (auto& f : all) {
      const double v = f.range->value(s);
      ++f.runs;
      if (v > f.range->limit) {
        ++f.beyond;
        f.max_value = std::max(f.max_value, v);
        r.beyond[static_cast<std::size_t>(k - begin)] = 1;
      }
    }
  }
  for (const auto& f : all)
    if (f.beyond > 0) r.findings.push_back(f);
  return r;
}

std::vector<std::string> scenario_validity(const sim::Scenario& s) {
  std::vector<std::string> out;
  for (const auto& range : validity_ranges()) {
    const double v = range.value(s);
    if (v <= range.limit) continue;
    char b[512];
    std::snprintf(b, sizeof b, "%s = %.3g > %g: past %s; the model extrapolates there", range.name, v, range.limit, range.source);
    out.push_back(b);
  }
  return out;
}

}  // namespace ftcmc::campaign
