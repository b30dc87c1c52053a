// Zero heap allocations inside the run loop, proved with a counting global operator new: a 60-s run
// allocates exactly as often as a 5-s run (set-up, trim, NDO design and the history reserve are the
// same), with and without logging, passing and failing, alone and in SIMD lockstep. Its own executable, so the replaced
// operator new counts nothing else.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include <filesystem>
#include <fstream>

#include "campaign/campaign_file.h"
#include "control/controller.h"
#include "run/lockstep.h"
#include "sim/scenario_file.h"
#include "sim/closed_loop.h"

namespace {
std::atomic<long> g_allocs{0};
}

// The replacements pair malloc with free by design; GCC's -Wmismatched-new-delete cannot see that.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) {
  ++g_allocs;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
// The nothrow forms too (std::stable_sort's buffer): every new here pairs with the free above.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocs;
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

using namespace ftcmc;

namespace {
long allocations(const sim::Scenario& base, double duration, bool log) {
  sim::Scenario s = base;
  s.duration_s = duration;
  sim::RunOptions o;
  o.log = log;
  const long before = g_allocs.load();
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(s, o);
  const long n = g_allocs.load() - before;
  EXPECT_TRUE(r.finite);
  return n;
}
}  // namespace

TEST(Allocations, NoneInsideTheRunLoop) {
  // With the test FMU (tests/control/fmu) for the law "fmu": an FMU's instance is set up per run,
  // and its steps allocate nothing on ftcmc's side.
  const sim::Scenario paper =
      sim::load_scenario(std::string(FTCMC_TEST_DATA_DIR) + "/scenarios/paper.ini", {{"fmu.path", FTCMC_TEST_FMU}}).scenario;
  for (const auto& law : control::controller_registry().all())
    for (bool log : {false, true}) {
      sim::Scenario s = paper;
      s.controller.variant = law.name;
      (void)allocations(s, 1, log);  // the law's NDO design, made once per process and shared by its runs
      const long short_run = allocations(s, 5, log), long_run = allocations(s, 60, log);
      EXPECT_GT(short_run, 0);  // the counter works: set-up allocates
      EXPECT_EQ(long_run, short_run) << law.name << (log ? " with" : " without") << " logging: " << long_run - short_run
                                     << " allocations grow with the run length";
    }
  // A run that trips a criterion and stops.
  sim::Scenario failing = paper;
  failing.faults.surface[0].loe = 0.95;
  failing.controller.variant = "ndi";
  failing.duration_s = 30;
  sim::RunOptions o;
  o.log = false;
  long before = g_allocs.load();
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(failing, o);
  const long n_fail = g_allocs.load() - before;
  ASSERT_NE(r.status, sim::RunStatus::Ok);
  EXPECT_LE(n_fail, allocations(paper, 5, false) + 1);  // + the reason string, copied out after the loop
}

TEST(Allocations, NoneInsideTheLockstepLoop) {
  // The same 24 runs in lanes (the widest ISA here, refilled as runs end), 41 s and 60 s long (the
  // paper's last fault starts at 40 s), every history logged and encoded: the set-ups and the
  // records allocate as often whatever the length, so the counts are equal if no step allocates.
  const std::string path = ::testing::TempDir() + "/alloc_lockstep.ini";
  {
    std::ofstream f(path);
    f << "[campaign]\nscenario = " << FTCMC_TEST_DATA_DIR << "/scenarios/paper.ini\nruns = 12\nseed = 3\ndesign = mc\n"
      << "variants = ndi_rbf_ndo, indi\n[dispersions]\naircraft.mass = uniform(13, 14)\n[output]\nhistories = all\n";
  }
  auto allocations_in_lanes = [&](const char* duration) {
    campaign::CampaignOverrides ov;
    ov.sets = {{"simulation.duration", duration}};
    const campaign::CampaignSpec c = campaign::load_campaign(path, ov);
    const campaign::DesignSampler sampler = campaign::campaign_sampler(c);
    std::vector<campaign::RunRecord> rows;
    rows.reserve(24);
    long i = 0;
    const long before = g_allocs.load();
    const campaign::LockstepStats st = campaign::fly_lockstep(
        c, model::best_simd_isa(),
        [&](campaign::LockstepJob& job) {
          if (i >= 24) return false;
          job.req = campaign::RunRequest(static_cast<std::uint64_t>(i / 2), static_cast<std::uint32_t>(i % 2));
          job.req.keep_history = true;  // logged and encoded as the file's chunks: per run, not per step
          job.req.retain = [](std::int32_t) { return true; };
          job.u = sampler.point(static_cast<std::uint64_t>(i / 2));
          ++i;
          return true;
        },
        [&](campaign::RunRecord&& r) { rows.push_back(std::move(r)); });
    const long n = g_allocs.load() - before;
    EXPECT_EQ(st.runs, 24);
    EXPECT_EQ(st.batched_runs, 24);
    for (const auto& r : rows) {
      EXPECT_EQ(r.status, 0) << "run " << r.run << " variant " << r.variant << ": " << r.reason;
      EXPECT_FALSE(r.chunks.empty()) << "run " << r.run << ": its history was not encoded";
    }
    return n;
  };
  // The laws' NDO designs, made once per process, and the workers' buffers at the longest width.
  (void)allocations_in_lanes("60");
  const long short_runs = allocations_in_lanes("41"), long_runs = allocations_in_lanes("60");
  EXPECT_GT(short_runs, 0);
  EXPECT_EQ(long_runs, short_runs) << long_runs - short_runs << " allocations grow with the run length in lockstep";
  std::filesystem::remove(path);
}
