// Zero heap allocations inside the run loop, proved with a counting global operator new: a 60-s run
// allocates exactly as often as a 5-s run (set-up, trim, NDO design and the history reserve are the
// same), with and without logging, passing and failing. Its own executable, so the replaced
// operator new counts nothing else.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "control/controller.h"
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
