#include <gtest/gtest.h>

#include "campaign/campaign_file.h"
#include "io/chunk_codec.h"
#include "support/test_util.h"
#include "util/error.h"

using namespace ftcmc;

namespace {
campaign::CampaignSpec smoke_with(io::Overrides sets) {
  campaign::CampaignOverrides ov;
  ov.sets = std::move(sets);
  return campaign::load_campaign(test::data_dir() + "/smoke.ini", ov);
}
}  // namespace

TEST(CampaignFile, HistoriesAreSzipUnlessALevelIsGivenOrARowIsShorterThanABlock) {
  EXPECT_EQ(smoke_with({}).output.compression, io::kSzip);
  EXPECT_EQ(smoke_with({{"output.compression", "0"}}).output.compression, 0);
  EXPECT_EQ(smoke_with({{"output.compression", "9"}}).output.compression, 9);
  // 60 s at 0.2 Hz is 13 samples, under SZIP's 16-sample block: deflate level 1 instead.
  const campaign::CampaignSpec tiny = smoke_with({{"output.log_rate", "0.2"}});
  ASSERT_LT(tiny.output.history_width, io::kSzipPixelsPerBlock);
  EXPECT_EQ(tiny.output.compression, 1);
  for (const char* bad : {"10", "-1", "gzip", "szip2", ""}) {
    try {
      smoke_with({{"output.compression", bad}});
      ADD_FAILURE() << "accepted output.compression = " << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.key(), "output.compression") << bad;
    }
  }
}
