#pragma once
// Every key a scenario can set (its own, its aircraft's, its laws'), with units, kind and whether a
// campaign may disperse it: what `ftcmc keys` lists and docs/scenario-file.md shows.
#include <optional>
#include <string>
#include <vector>

#include "sim/scenario_file.h"

namespace ftcmc::campaign {

struct KeyListing {
  std::string key;    ///< concrete: faults.elevator.loe, aircraft.aero.C_m_q, rbf.gamma
  std::string units;  ///< "" for words, flags and free text
  sim::KeyKind kind = sim::KeyKind::Parametric;
  std::string read_by;          ///< "scenario", "aircraft" or the registered laws that read it
  std::string not_dispersible;  ///< why a campaign may not disperse it; "" if it may
};

/// The scenario's keys in the order of its table, then the aircraft's (sorted), then the laws' (in
/// the order the first law that reads each lists them).
std::vector<KeyListing> key_listing();

/// Why a campaign may not disperse `key` (the seeds and the variant are the campaign's own; a file a
/// campaign flies is stored once in its output); nullopt if it may.
std::optional<std::string> why_not_dispersible(const std::string& key);

/// The listing as an aligned table, as JSON, and as the Markdown of docs/scenario-file.md's
/// generated section (the structural keys, then the parametric ones by section).
std::string keys_text(const std::vector<KeyListing>& keys);
std::string keys_json(const std::vector<KeyListing>& keys);
std::string keys_markdown(const std::vector<KeyListing>& keys);

}  // namespace ftcmc::campaign
