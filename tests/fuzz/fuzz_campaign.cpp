// Campaign files: refused with InputError, or a campaign whose every dispersion's support (ends and
// pairs of ends) gives valid scenarios.
#include <cstdlib>

#include "fuzz_common.h"
#include "campaign/campaign_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  static ftcmc::model::SourceCache cache;
  ftcmc::fuzz::expect_clean([&] {
    const auto doc = ftcmc::io::IniDoc::parse_string(text, "fuzz_campaign.ini");
    const auto c = ftcmc::campaign::read_campaign(doc, ftcmc::fuzz::data_dir(), &cache);
    if (c.runs < 1 || c.runs > ftcmc::campaign::kMaxRuns || c.variants.empty()) std::abort();
  });
  return 0;
}
