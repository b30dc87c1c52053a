#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <new>
#include <stdexcept>
#include <string>
#include <thread>

#include "run/parallel_error.h"

using ftcmc::campaign::ParallelError;

// A throw on one worker of a region comes back on the calling thread after the region, and the other
// workers see it and stop taking work (without the guard the process would end in std::terminate).
TEST(ParallelError, AWorkersThrowIsRethrownAfterTheRegionAndStopsTheOthers) {
  ParallelError error;
  std::atomic<int> done{0}, skipped{0};
#pragma omp parallel for schedule(dynamic, 1) num_threads(2)
  for (int i = 0; i < 2000; ++i) {
    if (error.any()) {
      ++skipped;
      continue;
    }
    error.guard([&] {
      if (i == 10) throw std::runtime_error("worker " + std::to_string(i));
      std::this_thread::sleep_for(std::chrono::microseconds(50));  // work, so that the others see the throw
      ++done;
    });
  }
  EXPECT_TRUE(error.any());
  EXPECT_GT(skipped.load(), 0);
  EXPECT_EQ(done.load() + skipped.load() + 1, 2000);
  try {
    error.rethrow();
    FAIL() << "nothing rethrown";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "worker 10");
  }
}

// Of several throws the first kept is rethrown; any type, not only std::exception.
TEST(ParallelError, KeepsOneOfManyThrowsOfAnyType) {
  ParallelError error;
#pragma omp parallel num_threads(2)
  error.guard([] { throw std::bad_alloc(); });
  EXPECT_THROW(error.rethrow(), std::bad_alloc);

  ParallelError none;
#pragma omp parallel num_threads(2)
  none.guard([] {});
  EXPECT_FALSE(none.any());
  EXPECT_NO_THROW(none.rethrow());

  ParallelError odd;
  odd.guard([] { throw 42; });
  EXPECT_THROW(odd.rethrow(), int);
}
