// The assembly decides completeness from the records themselves; the summary leaves invalid_input
// runs out of the failure rates; a drawn scenario that breaks the scenario's rules is a result.
#include <gtest/gtest.h>

#include <filesystem>

#include "run/runner.h"
#include "campaign/campaign_file.h"
#include "store/file_facts.h"
#include "store/output.h"
#include "io/hdf5_file.h"
#include "support/test_util.h"
#include "util/error.h"

using namespace ftcmc;

namespace {

class VectorSource : public campaign::RecordStream {
 public:
  explicit VectorSource(std::vector<campaign::RunRecord> r) : r_(std::move(r)) {}
  std::size_t size() const override { return r_.size(); }
  std::size_t with_history() const override { return 0; }
  bool next(std::size_t n, std::vector<campaign::RunRecord>& out) override {
    const std::size_t e = std::min(at_ + n, r_.size());
    out.assign(r_.begin() + static_cast<long>(at_), r_.begin() + static_cast<long>(e));
    at_ = e;
    return !out.empty();
  }

 private:
  std::vector<campaign::RunRecord> r_;
  std::size_t at_ = 0;
};

campaign::CampaignSpec smoke(long runs) {
  campaign::CampaignOverrides ov;
  ov.runs = runs;
  return campaign::load_campaign(test::data_dir() + "/smoke.ini", ov);
}

campaign::CampaignProvenance provenance(const campaign::CampaignSpec& c) {
  campaign::CampaignProvenance p;
  p.range = {0, c.runs};
  p.hash = campaign::campaign_text_hash(c.effective_text, c.scenario_text);  // a reader checks it
  return p;
}

campaign::RunRecord rec(std::uint32_t run, std::uint32_t variant, sim::RunStatus st, std::size_t dims) {
  campaign::RunRecord r;
  r.run = run;
  r.variant = variant;
  r.status = static_cast<std::int32_t>(st);
  r.inputs.assign(dims, 0.25);
  r.metrics.fill(0.5);
  return r;
}

}  // namespace

TEST(CampaignOutput, CompleteOnlyWithEveryRunAndVariantAndInvalidRunsLeftOutOfTheRates) {
  const auto c = smoke(3);
  const std::size_t d = c.dispersions.size();
  using S = sim::RunStatus;
  std::vector<campaign::RunRecord> all = {rec(0, 0, S::Ok, d),           rec(0, 1, S::Ok, d), rec(1, 0, S::LossOfControl, d),
                                          rec(1, 1, S::Ok, d),           rec(2, 0, S::InvalidInput, d),
                                          rec(2, 1, S::InvalidInput, d)};
  const std::string out = ::testing::TempDir() + "/t_assembly.h5";
  VectorSource full(all);
  const auto rep = campaign::assemble_campaign(out, full, c, campaign::campaign_attributes(c, provenance(c)), {0, c.runs});
  EXPECT_TRUE(rep.complete);
  const auto s = campaign::read_summary(out);
  ASSERT_EQ(s.variants.size(), 2u);
  EXPECT_EQ(s.variants[0].runs, 3);
  EXPECT_EQ(s.variants[0].invalid, 1);
  EXPECT_EQ(s.variants[0].failures, 1);
  EXPECT_DOUBLE_EQ(s.variants[0].failure_rate, 0.5);  // 1 of the 2 flown runs, not 1 of 3
  EXPECT_DOUBLE_EQ(s.variants[1].failure_rate, 0.0);
  EXPECT_EQ(s.pairs[0].a_fail_b_ok, 1);
  // One (run, variant) missing: the file says it is incomplete.
  all.erase(all.begin() + 3);
  VectorSource partial(all);
  EXPECT_FALSE(campaign::assemble_campaign(out, partial, c, campaign::campaign_attributes(c, provenance(c)), {0, c.runs}).complete);
  EXPECT_EQ(io::h5_read_string_attribute(out, "/", "complete"), "0");
  EXPECT_FALSE(campaign::read_summary(out).complete);
}

TEST(CampaignOutput, ADrawThatBreaksTheScenarioRulesIsInvalidInputNotAFailure) {
  // Widen a dispersion past what the load-time probes allowed (as a joint draw of several keys
  // could): the run is not flown and says why.
  auto c = smoke(4);
  c.dispersions[0].dist = campaign::parse_distribution("uniform(0.9, 1.5)");  // faults.elevator.loe
  ASSERT_EQ(c.dispersions[0].key, "faults.elevator.loe");
  model::SourceCache cache;
  const auto sampler = campaign::campaign_sampler(c);
  int invalid = 0;
  for (std::uint64_t k = 0; k < 4; ++k) {
    const auto r = campaign::simulate_run(c, sampler, campaign::RunRequest{k, 0});
    if (r.inputs[0] >= 1) {
      EXPECT_EQ(r.status, static_cast<std::int32_t>(sim::RunStatus::InvalidInput));
      EXPECT_NE(r.reason.find("faults.elevator.loe"), std::string::npos) << r.reason;
      ++invalid;
    }
  }
  EXPECT_GE(invalid, 1);
}
