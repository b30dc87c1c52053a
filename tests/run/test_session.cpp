#include <gtest/gtest.h>

#include <filesystem>

#include "campaign/campaign_file.h"
#include "io/chunk_codec.h"
#include "io/hdf5_file.h"
#include "run/runner.h"
#include "run/session.h"
#include "support/test_util.h"

using namespace ftcmc;
using namespace ftcmc::campaign;

TEST(Session, AResumeGoesOnInTheCodecItsJournalWasWrittenIn) {
  // A journal begun in deflate 1 (a build whose default that was: the same campaign text, so the
  // same hash) resumed by a build whose default is SZIP: the resume adopts the journal's codec
  // instead of refusing it, and the file's tables are deflate 1 throughout.
  CampaignOverrides ov;
  ov.runs = 3;
  const CampaignSpec now = load_campaign(test::data_dir() + "/smoke.ini", ov);
  ASSERT_EQ(now.output.compression, io::kSzip);
  CampaignSpec before = now;
  before.output.compression = 1;
  const std::string out = ::testing::TempDir() + "/session_codec.h5";
  std::filesystem::remove(out);
  std::filesystem::remove(journal_path(out));
  {
    SessionOptions so;
    so.out = out;
    so.range = {0, now.runs};
    so.quiet = true;
    OutputSession begun(before, so);  // its journal's header, then a kill before any run
  }
  ASSERT_EQ(resumed_history_codec(out), std::optional<int>(1));
  RunnerOptions o;
  o.out = out;
  o.resume = true;
  o.quiet = true;
  o.threads = 1;
  const RunnerReport rep = run_campaign(now, o);
  EXPECT_TRUE(rep.complete);
  EXPECT_FALSE(std::filesystem::exists(journal_path(out)));
  const io::H5Reader f(out);
  EXPECT_GT(f.length("/timeseries/index_run"), 0u);
  EXPECT_EQ(f.row_codec("/timeseries/phi"), std::optional<int>(1));
  std::filesystem::remove(out);
  EXPECT_EQ(resumed_history_codec(out), std::nullopt);  // nothing to resume
}
