#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <map>

#include <chrono>
#include <mutex>
#include <stdexcept>

#include "campaign/campaign_file.h"
#include "control/controller.h"
#include "run/lockstep.h"
#include "sim/metric_schema.h"
#include "support/test_util.h"

using namespace ftcmc;
using namespace ftcmc::campaign;

namespace {

CampaignSpec campaign_of(const char* name, long runs, io::Overrides sets = {}) {
  CampaignOverrides ov;
  ov.runs = runs;
  ov.sets = std::move(sets);
  return load_campaign(test::data_dir() + "/" + name + ".ini", ov);
}

RunRequest request(long k, long v) {
  RunRequest r{static_cast<std::uint64_t>(k), static_cast<std::uint32_t>(v)};
  r.keep_history = true;  // every history kept, so that the chunks are compared too
  r.retain = [](std::int32_t) { return true; };
  return r;
}

using Rows = std::map<std::pair<std::uint32_t, std::uint32_t>, RunRecord>;

Rows fly_alone(const CampaignSpec& c) {
  Rows out;
  const DesignSampler sampler = campaign_sampler(c);
  for (long k = 0; k < c.runs; ++k)
    for (long v = 0; v < static_cast<long>(c.variants.size()); ++v) {
      RunRecord r = simulate_point(c, sampler.point(static_cast<std::uint64_t>(k)), request(k, v));
      out[{r.run, r.variant}] = std::move(r);
    }
  return out;
}

Rows fly_lanes(const CampaignSpec& c, model::SimdIsa isa, LockstepStats* stats) {
  Rows out;
  const DesignSampler sampler = campaign_sampler(c);
  const long V = static_cast<long>(c.variants.size()), total = c.runs * V;
  long i = 0;
  *stats = fly_lockstep(
      c, isa,
      [&](LockstepJob& job) {
        if (i >= total) return false;
        job.req = request(i / V, i % V);
        job.u = sampler.point(static_cast<std::uint64_t>(i / V));
        ++i;
        return true;
      },
      [&](RunRecord&& r) { out[{r.run, r.variant}] = std::move(r); });
  return out;
}

bool same(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

// Every field of every row the same bits, the measured wall time apart.
void expect_same_rows(const Rows& want, const Rows& got, const char* what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (const auto& [key, w] : want) {
    const RunRecord& g = got.at(key);
    const std::string at = std::string(what) + ": run " + std::to_string(key.first) + " variant " + std::to_string(key.second);
    EXPECT_EQ(g.status, w.status) << at;
    EXPECT_TRUE(same(g.t_fail, w.t_fail)) << at;
    EXPECT_EQ(g.reason, w.reason) << at;
    ASSERT_EQ(g.inputs.size(), w.inputs.size()) << at;
    for (std::size_t j = 0; j < w.inputs.size(); ++j) EXPECT_TRUE(same(g.inputs[j], w.inputs[j])) << at;
    for (std::size_t m = 0; m < w.metrics.size(); ++m) {
      if (m == sim::kWallTimeMetric) continue;
      EXPECT_TRUE(same(g.metrics[m], w.metrics[m])) << at << " metric " << m << ": " << g.metrics[m] << " against " << w.metrics[m];
    }
    EXPECT_EQ(g.samples, w.samples) << at;
    EXPECT_EQ(g.chunks, w.chunks) << at << " (history)";
  }
}

void expect_every_width_flies_the_scalar_bits(const CampaignSpec& c, bool expect_batched) {
  const Rows want = fly_alone(c);
  for (model::SimdIsa isa : {model::SimdIsa::Scalar, model::SimdIsa::Avx2, model::SimdIsa::Avx512}) {
    if (!model::simd_isa_available(isa)) {
      std::printf("  %s: not on this machine, not compared\n", model::simd_isa_name(isa));
      continue;
    }
    LockstepStats st;
    const Rows got = fly_lanes(c, isa, &st);
    expect_same_rows(want, got, model::simd_isa_name(isa));
    EXPECT_EQ(st.runs, static_cast<long>(want.size()));
    if (expect_batched) {
      EXPECT_EQ(st.batched_runs, st.runs);
      // Lanes refill as runs end: over the whole flight they stay nearly full (the last runs drain).
      const double fill = static_cast<double>(st.lane_periods) / (static_cast<double>(st.periods) * model::simd_width(isa));
      std::printf("  %s: %ld runs, %ld periods, lanes %.1f %% busy\n", model::simd_isa_name(isa), st.runs, st.periods, 100 * fill);
      if (model::simd_width(isa) > 1) {
        EXPECT_GT(fill, 0.75);
      }
    } else {
      EXPECT_EQ(st.batched_runs, 0);
    }
  }
}

// The ndi law, wrapped: "lockstep_throws" throws a plain exception (not a LawFailure) from its step
// once t >= 2 s; "lockstep_exclusive" holds a process-wide lock for its whole flight, as an FMU that
// allows one instance per process does (two of its runs on one thread would wait for each other: it
// gives up after 2 s instead of hanging the test).
class WrappedNdi final : public control::Controller {
 public:
  WrappedNdi(const control::ControllerContext& c, bool throws, bool exclusive)
      : inner_(control::default_law_setup("ndi", c.dt_s).factory(c)), throws_(throws) {
    if (exclusive) {
      lock_ = std::unique_lock<std::timed_mutex>(turn(), std::defer_lock);
      if (!lock_.try_lock_for(std::chrono::seconds(2))) throw std::runtime_error("the exclusive law waited for itself");
    }
  }
  control::ControllerOutput step(const control::ControllerInput& in) override {
    if (throws_ && in.t_s >= 2.0) throw std::runtime_error("the test law gave up");
    return inner_->step(in);
  }

 private:
  static std::timed_mutex& turn() {
    static std::timed_mutex m;
    return m;
  }
  std::unique_ptr<control::Controller> inner_;
  bool throws_;
  std::unique_lock<std::timed_mutex> lock_;
};

void register_wrapped_laws() {
  static const bool done = [] {
    for (const bool exclusive : {false, true}) {
      control::ControllerInfo info;
      info.name = exclusive ? "lockstep_exclusive" : "lockstep_throws";
      info.configure = [exclusive](io::IniReader&, const control::LawEnvironment&) -> control::LawSetup {
        control::LawSetup s([exclusive](const control::ControllerContext& c) -> std::unique_ptr<control::Controller> {
          return std::make_unique<WrappedNdi>(c, !exclusive, exclusive);
        });
        s.exclusive = exclusive;
        return s;
      };
      control::controller_registry().add(std::move(info));
    }
    return true;
  }();
  (void)done;
}

}  // namespace

// A law that throws mid-flight ends that run as a solver failure, with the record flown alone gives;
// the other lanes fly on. A law that holds a per-process resource flies its runs one at a time.
TEST(Lockstep, ThrowingAndExclusiveLawsGiveTheRowsTheyGiveAlone) {
  register_wrapped_laws();
  const CampaignSpec c = campaign_of("paper_robustness", 5, {{"campaign.variants", "lockstep_throws,ndi,lockstep_exclusive"}});
  const Rows want = fly_alone(c);
  int thrown = 0;
  for (const auto& [key, r] : want)
    if (key.second == 0) {
      EXPECT_EQ(r.status, static_cast<std::int32_t>(sim::RunStatus::SolverFailure));
      EXPECT_NE(r.reason.find("the test law gave up"), std::string::npos) << r.reason;
      ++thrown;
    }
  EXPECT_EQ(thrown, 5);
  for (model::SimdIsa isa : {model::SimdIsa::Avx2, model::SimdIsa::Avx512}) {
    if (!model::simd_isa_available(isa)) continue;
    LockstepStats st;
    expect_same_rows(want, fly_lanes(c, isa, &st), model::simd_isa_name(isa));
    EXPECT_EQ(st.runs, 15);
    EXPECT_EQ(st.batched_runs, 5);  // ndi's; the thrown ones end as failures, the exclusive ones fly alone
  }
}

// The paper's campaign, every shipped law: failures end lanes early and the next run takes the lane.
TEST(Lockstep, EveryLaneWidthAndIsaFliesTheScalarBits) {
  const CampaignSpec c = campaign_of("paper_robustness", 6, {{"output.histories", "all"}});
  expect_every_width_flies_the_scalar_bits(c, true);
}

// Gusts (each lane its own stream), icing and the mavsim motor model.
TEST(Lockstep, GustsIcingAndTheMotorModelFlyTheScalarBits) {
  const CampaignSpec c = campaign_of("paper_robustness", 4,
                                     {{"campaign.variants", "ndi_rbf_ndo,indi"}, {"wind.gusts", "true"}, {"wind.steady_ned", "3, -2, 0.5"}, {"aircraft.file", "aerosonde_mavsim"}});
  expect_every_width_flies_the_scalar_bits(c, true);
}

// A run the batch cannot integrate (another integrator) flies alone, with its own bits.
TEST(Lockstep, RunsThatCannotBatchFlyAlone) {
  const CampaignSpec c = campaign_of("paper_robustness", 2, {{"campaign.variants", "ndi"}, {"simulation.integrator", "arkode"}});
  expect_every_width_flies_the_scalar_bits(c, false);
}

// What the caller's emit throws is the caller's: it leaves fly_lockstep once, and the run is not
// emitted a second time as a failure of its own (here a run that flies alone, then one in lanes).
TEST(Lockstep, WhatEmitThrowsLeavesOnceWithoutASecondRecord) {
  for (const char* integrator : {"arkode", "rk4"}) {
    const CampaignSpec c = campaign_of("paper_robustness", 2, {{"campaign.variants", "ndi"}, {"simulation.integrator", integrator}});
    const DesignSampler sampler = campaign_sampler(c);
    if (!model::simd_isa_available(model::SimdIsa::Avx2)) GTEST_SKIP() << "no AVX2 on this machine: no lanes to fly in";
    for (model::SimdIsa isa : {model::SimdIsa::Avx2, model::SimdIsa::Avx512}) {
      if (!model::simd_isa_available(isa)) continue;
      long given = 0, emitted = 0;
      EXPECT_THROW(fly_lockstep(
                       c, isa,
                       [&](LockstepJob& job) {
                         if (given >= c.runs) return false;
                         job.req = request(given, 0);
                         job.u = sampler.point(static_cast<std::uint64_t>(given));
                         ++given;
                         return true;
                       },
                       [&](RunRecord&&) {
                         ++emitted;
                         throw std::runtime_error("the caller's queue is gone");
                       }),
                   std::runtime_error)
          << integrator;
      EXPECT_EQ(emitted, 1) << integrator << " " << model::simd_isa_name(isa);
    }
  }
}
