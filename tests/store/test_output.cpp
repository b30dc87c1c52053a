// The assembly decides completeness from the records themselves; the summary leaves invalid_input
// runs out of the failure rates; a drawn scenario that breaks the scenario's rules is a result.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "run/runner.h"
#include "campaign/campaign_file.h"
#include "store/file_facts.h"
#include "store/output.h"
#include "io/hdf5_file.h"
#include "io/chunk_codec.h"
#include "sim/closed_loop.h"
#include "sim/metric_schema.h"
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

// A journal is read a few records at a time into the same memory: its file holds the rows and the
// history chunks of the same records assembled from whole blocks, over several blocks of /runs
// (2048 rows) with records with and without a history interleaved (their buffers change hands).
TEST(CampaignOutput, AJournalReadAFewRecordsAtATimeGivesTheRowsOfWholeBlocks) {
  const auto c = smoke(2100);
  const std::size_t V = c.variants.size(), d = c.dispersions.size(), nch = sim::closed_loop_channels().size();
  ASSERT_GE(V * static_cast<std::size_t>(c.runs), 2u * 2048 + 1);
  std::mt19937 rng(7);
  io::ChunkEncoder enc(c.output.compression);
  std::vector<float> row(c.output.history_width);
  std::vector<campaign::RunRecord> all;
  for (std::uint32_t k = 0; k < static_cast<std::uint32_t>(c.runs); ++k)
    for (std::uint32_t v = 0; v < V; ++v) {
      campaign::RunRecord r = rec(k, v, (k + v) % 3 == 0 ? sim::RunStatus::LossOfControl : sim::RunStatus::Ok, d);
      r.reason = "run " + std::to_string(k);
      r.t_fail = r.status == static_cast<std::int32_t>(sim::RunStatus::Ok) ? std::numeric_limits<double>::quiet_NaN() : 0.01 * k;
      for (auto& x : r.inputs) x = std::uniform_real_distribution<double>(-1, 1)(rng);
      r.metrics[0] = std::uniform_real_distribution<double>(-1, 1)(rng);
      if ((k * 7 + v) % 16 < 2) {  // a history on one record in eight, of varying length
        r.samples = 1 + rng() % 64;
        r.chunks.resize(nch);
        for (auto& chunk : r.chunks) {
          for (std::size_t i = 0; i < row.size(); ++i)
            row[i] = i < r.samples ? std::uniform_real_distribution<float>(-3, 3)(rng) : std::numeric_limits<float>::quiet_NaN();
          enc.encode(row.data(), row.size(), chunk);
        }
      }
      all.push_back(std::move(r));
    }
  campaign::JournalHeader h;
  h.campaign_hash = 1;
  h.schema_hash = campaign::record_schema_hash();
  h.created = "2026-12-24T00:00:00Z";
  h.dims = static_cast<std::uint32_t>(d);
  h.variants = static_cast<std::uint32_t>(V);
  h.channels = static_cast<std::uint32_t>(nch);
  h.run_begin = 0;
  h.run_end = static_cast<std::uint64_t>(c.runs);
  h.history_width = c.output.history_width;
  h.history_level = c.output.compression;
  h.extra = 0;
  const std::string dir = ::testing::TempDir(), jpath = dir + "/t_blocks.journal";
  {
    campaign::JournalWriter w(jpath, h, false, 0);
    for (const auto& r : all) w.append(r);  // in order, as a one-thread flight writes them
  }
  const auto attrs = campaign::campaign_attributes(c, provenance(c));
  campaign::JournalStream journal(jpath, h);
  ASSERT_LT(journal.block(), 2048u);
  ASSERT_TRUE(campaign::assemble_campaign(dir + "/t_blocks_journal.h5", journal, c, attrs, {0, c.runs}).complete);
  VectorSource whole(all);
  ASSERT_TRUE(campaign::assemble_campaign(dir + "/t_blocks_whole.h5", whole, c, attrs, {0, c.runs}).complete);

  campaign::H5CampaignStream a(dir + "/t_blocks_journal.h5", c), b(dir + "/t_blocks_whole.h5", c);
  ASSERT_EQ(a.size(), all.size());
  ASSERT_EQ(b.size(), all.size());
  std::vector<campaign::RunRecord> ra, rb;
  std::size_t seen = 0, histories = 0;
  while (a.next(1000, ra)) {
    ASSERT_TRUE(b.next(1000, rb));
    ASSERT_EQ(ra.size(), rb.size());
    for (std::size_t i = 0; i < ra.size(); ++i, ++seen) {
      const auto& want = all[seen];
      for (const auto* got : {&ra[i], &rb[i]}) {
        ASSERT_EQ(got->run, want.run);
        ASSERT_EQ(got->variant, want.variant);
        EXPECT_EQ(got->status, want.status);
        EXPECT_EQ(got->reason, want.reason);
        EXPECT_TRUE(got->t_fail == want.t_fail || (std::isnan(got->t_fail) && std::isnan(want.t_fail)));
        EXPECT_EQ(got->inputs, want.inputs);
        EXPECT_EQ(got->metrics, want.metrics);
        EXPECT_EQ(got->samples, want.samples);
        EXPECT_EQ(got->chunks, want.chunks) << "run " << want.run << " variant " << want.variant;
      }
      histories += want.samples > 0;
    }
  }
  EXPECT_EQ(seen, all.size());
  EXPECT_GT(histories, 400u);
}

// The summary written with the file (its columns read back through the assembly's kept blocks) is
// the one recomputed from the finished file, bit for bit, also for a file larger than the blocks kept.
TEST(CampaignOutput, TheStoredSummaryIsTheOneRecomputedFromTheFile) {
  const auto c = smoke(20000);
  const std::size_t V = c.variants.size(), d = c.dispersions.size();
  ASSERT_GE(V * static_cast<std::size_t>(c.runs), 40000u);  // over the 32,768 rows whose blocks are kept
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> x(-5, 5);
  std::vector<campaign::RunRecord> all;
  for (std::uint32_t k = 0; k < static_cast<std::uint32_t>(c.runs); ++k)
    for (std::uint32_t v = 0; v < V; ++v) {
      campaign::RunRecord r = rec(k, v, rng() % 4 == 0 ? sim::RunStatus::LossOfControl : sim::RunStatus::Ok, d);
      for (auto& m : r.metrics) m = x(rng);
      all.push_back(std::move(r));
    }
  const std::string out = ::testing::TempDir() + "/t_summary_large.h5";
  VectorSource src(all);
  ASSERT_TRUE(campaign::assemble_campaign(out, src, c, campaign::campaign_attributes(c, provenance(c)), {0, c.runs}).complete);
  const campaign::CampaignSummary again = campaign::read_summary(out);
  const std::vector<double> levels = io::H5Reader(out).doubles("/summary/quantile_levels");
  ASSERT_EQ(levels, again.levels);
  const io::H5Reader f(out);
  for (const auto& m : sim::metric_fields()) {
    std::size_t rows = 0, cols = 0;  // variants x levels, in float64 as written
    const std::vector<double> stored = f.doubles_2d(std::string("/summary/quantiles/") + m.name, rows, cols);
    ASSERT_EQ(rows, V) << m.name;
    ASSERT_EQ(cols, levels.size()) << m.name;
    for (std::size_t v = 0; v < V; ++v)
      for (std::size_t l = 0; l < levels.size(); ++l)
        EXPECT_EQ(stored[v * levels.size() + l], again.variants[v].quantiles.at(m.name)[l]) << m.name << " variant " << v << " level " << l;
  }
}
