#pragma once
// A campaign compiled once: its scenario read with the campaign's own keys set (a draft, parsed once
// from the stored texts), and each dispersed key compiled into a setter. A run is then what it
// changes: its design point, its index and its variant; its scenario is the draft copied, the drawn
// values set, and finalized. No text is parsed per run (docs/campaign.md, "What a run is").
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "campaign/spec.h"
#include "model/aircraft_file.h"
#include "sim/scenario_file.h"

namespace ftcmc::campaign {

class CampaignModel {
 public:
  /// Reads the campaign's scenario with its overrides (InputError with the file, line and key the
  /// overrides came from) and compiles its dispersions.
  CampaignModel(const CampaignSpec& c, model::SourceCache* cache);

  /// The scenario of run k for variant vi at design point u (one coordinate in [0, 1) per dispersed
  /// key, mapped through the distributions of `dispersions`: the campaign's). Throws InputError for a
  /// draw that breaks the scenario's rules (the run is invalid_input).
  sim::Scenario scenario(const std::vector<Dispersion>& dispersions, const std::vector<double>& u, std::uint64_t run,
                         std::uint32_t vi) const;
  /// The draft of a design point before finalize: the drawn values set, nothing checked (cheap).
  sim::ScenarioDraft draft(const std::vector<Dispersion>& dispersions, const std::vector<double>& u) const;
  /// The scenario with the given dispersions at the given values (as a distribution's text gives
  /// them), flying the scenario's own law: what the campaign file's probes check.
  sim::Scenario probe(const std::vector<std::pair<std::size_t, std::string>>& values) const;
  /// The base draft, as the scenario and the campaign's keys wrote it (before finalize: every fault
  /// family written is there, whatever a written mode keeps).
  const sim::ScenarioDraft& base_draft() const { return base_; }
  /// The base scenario: no dispersion set (its aircraft and k' table are every run's).
  sim::Scenario base() const { return sim::finalize_scenario(base_); }
  /// The texts of the aircraft file and the k' table every run flies, for the file's provenance.
  const std::string& aircraft_text() const { return aircraft_text_; }
  const std::string& kprime_text() const { return kprime_text_; }

 private:
  sim::ScenarioDraft base_;
  std::vector<sim::KeySetter> setters_;
  std::vector<bool> numeric_;  // a dispersion drawn as a number (else as a word of a choice)
  std::vector<std::string> variants_;
  std::uint64_t seed_ = 0;
  bool saltelli_ = false;
  std::uint64_t rows_per_base_ = 1;
  double log_rate_hz_ = 0;
  std::string aircraft_text_, kprime_text_;
};

}  // namespace ftcmc::campaign
