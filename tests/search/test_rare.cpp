// The rare-event search's own arithmetic (the estimate itself: test_subset_simulation.cpp).
#include <gtest/gtest.h>

#include "search/rare.h"

using namespace ftcmc;
using search::LevelStats;
using search::State;

// The progress bar's total for rare: the expected evaluations, not the bound.
TEST(RareProgress, TheTotalIsTheExpectedCountNotTheBound) {
  search::RareOptions o;
  o.samples_per_level = 1000;
  o.p0 = 0.1;
  o.max_levels = 10;
  const long bound = 1000 + 9 * 900;
  State st;
  EXPECT_EQ(search::rare_expected_evaluations(st, o, bound), 1900);  // level 0 and one more
  LevelStats l0, l1;
  l0.threshold = 0.8;
  st.levels = {l0};
  st.evaluations = 1000;
  EXPECT_EQ(search::rare_expected_evaluations(st, o, bound), 1900);
  // Thresholds 0.8 then 0.6: 0.2 a level, 3 more to reach 0.
  l1.threshold = 0.6;
  st.levels = {l0, l1};
  st.evaluations = 1900;
  EXPECT_EQ(search::rare_expected_evaluations(st, o, bound), 1900 + 3 * 900);
  // No progress of the threshold: the bound (the levels left to max_levels).
  l1.threshold = 0.8;
  st.levels = {l0, l1};
  EXPECT_EQ(search::rare_expected_evaluations(st, o, bound), bound);
  // Converged: what was flown.
  st.converged = true;
  EXPECT_EQ(search::rare_expected_evaluations(st, o, bound), 1900);
}
