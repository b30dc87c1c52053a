#pragma once
// A campaign rebuilt from the texts a campaign file stores (campaign, scenario, aircraft, k' table),
// so that replay and merge need the file alone. The texts must still hash to the file's hash.
#include <memory>
#include <string>
#include <vector>

#include "campaign/spec.h"
#include "io/hdf5_file.h"
#include "io/paths.h"
#include "model/aircraft_file.h"

namespace ftcmc::campaign {

class StoredCampaign {
 public:
  /// Throws InputError for a file that is not a campaign file of format version 1, or whose stored
  /// texts no longer match its hash (edited or damaged).
  explicit StoredCampaign(const io::H5Reader& f);
  ~StoredCampaign();
  StoredCampaign(const StoredCampaign&) = delete;
  StoredCampaign& operator=(const StoredCampaign&) = delete;
  const CampaignSpec& spec() const { return spec_; }
  model::SourceCache& cache() { return *cache_; }

 private:
  std::string dir_;  // a private temporary folder with the texts, removed with this object (or a signal)
  std::vector<std::unique_ptr<io::CleanupOnSignal>> cleanup_;
  std::unique_ptr<model::SourceCache> cache_;
  CampaignSpec spec_;
};

}  // namespace ftcmc::campaign
