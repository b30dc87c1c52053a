#include <gtest/gtest.h>

#include <map>
#include <vector>

#include <algorithm>
#include <set>

#include "campaign/design.h"

using namespace ftcmc::campaign;

TEST(Design, SobolMatchesItsKnownFirstPoints) {
  // The first eight points of the two-dimensional Sobol sequence (Joe-Kuo direction numbers).
  // Boost's generator omits the all-zero origin, so its point k is the sequence's point k + 1.
  const double d1[8] = {0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125};
  const double d2[8] = {0, 0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625};
  for (int k = 0; k < 7; ++k) {
    const auto u = DesignSampler::sobol_raw(2, static_cast<std::uint64_t>(k));
    EXPECT_DOUBLE_EQ(u[0], d1[k + 1]) << k;
    EXPECT_DOUBLE_EQ(u[1], d2[k + 1]) << k;
  }
}

TEST(Design, SobolShiftIsSeededAndStaysInTheUnitCube) {
  const DesignSampler a(Design::Sobol, 1, 3, 64), b(Design::Sobol, 1, 3, 64), c(Design::Sobol, 2, 3, 64);
  EXPECT_EQ(a.point(5), b.point(5));
  EXPECT_NE(a.point(5), c.point(5));
  for (std::uint64_t k = 0; k < 64; ++k)
    for (double v : a.point(k)) {
      EXPECT_GE(v, 0.0);
      EXPECT_LT(v, 1.0);
    }
}

TEST(Design, LhsPutsOnePointInEachStratumPerDimension) {
  const std::size_t N = 50, d = 4;
  const DesignSampler s(Design::Lhs, 9, d, N);
  std::vector<std::set<int>> strata(d);
  for (std::size_t k = 0; k < N; ++k) {
    const auto u = s.point(k);
    for (std::size_t j = 0; j < d; ++j) strata[j].insert(static_cast<int>(u[j] * N));
  }
  for (std::size_t j = 0; j < d; ++j) EXPECT_EQ(strata[j].size(), N) << j;
}

TEST(Design, PointsDependOnlyOnSeedAndRun) {
  for (Design des : {Design::MonteCarlo, Design::Lhs, Design::Sobol}) {
    const DesignSampler s(des, 42, 3, 100);
    const auto forward = s.point(37);
    for (std::uint64_t k = 99;; --k) {  // any order
      (void)s.point(k);
      if (k == 0) break;
    }
    EXPECT_EQ(s.point(37), forward);
    const DesignSampler again(des, 42, 3, 100);
    EXPECT_EQ(again.point(37), forward);
  }
}

#include "run/shard.h"
#include "util/error.h"

TEST(Shards, RangesTileTheRunsAndTheEnvironmentGivesTheIndex) {
  using namespace ftcmc::campaign;
  // floor(I R / N): ragged ranges that tile [0, R) without gap or overlap.
  for (long R : {8L, 300L, 1001L})
    for (int N : {1, 3, 7})
      if (N <= R) {
        long next = 0;
        for (int i = 0; i < N; ++i) {
          const RunRange r = shard_range(R, ShardChoice{i, N, "--shard"});
          EXPECT_EQ(r.begin, next);
          EXPECT_EQ(r.begin, static_cast<long>(static_cast<long long>(i) * R / N));
          next = r.end;
        }
        EXPECT_EQ(next, R);
      }
  std::map<std::string, std::string> env;
  auto get = [&](const char* n) -> const char* {
    const auto it = env.find(n);
    return it == env.end() ? nullptr : it->second.c_str();
  };
  env = {{"SLURM_ARRAY_TASK_ID", "12"}, {"SLURM_ARRAY_TASK_MIN", "10"}, {"SLURM_ARRAY_TASK_COUNT", "4"}};
  auto s = parse_shard("auto", get);
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 4);
  EXPECT_EQ(s.source, "SLURM_ARRAY_TASK_ID");
  env = {{"SLURM_ARRAY_TASK_ID", "2"}, {"SLURM_ARRAY_TASK_MIN", "2"}, {"SLURM_ARRAY_TASK_COUNT", "1"}};  // one index resubmitted
  s = parse_shard("auto/4", get);
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 4);
  env = {{"OMPI_COMM_WORLD_RANK", "1"}, {"OMPI_COMM_WORLD_SIZE", "2"}};
  EXPECT_EQ(parse_shard("auto", get).index, 1);
  env = {{"PMI_RANK", "0"}, {"PMI_SIZE", "3"}};
  EXPECT_EQ(parse_shard("auto", get).count, 3);
  env = {{"FTCMC_SHARD_INDEX", "5"}, {"FTCMC_SHARD_COUNT", "6"}, {"SLURM_ARRAY_TASK_ID", "0"}};  // ours first
  EXPECT_EQ(parse_shard("auto", get).index, 5);
  env = {{"JOB_COMPLETION_INDEX", "3"}};
  EXPECT_EQ(parse_shard("auto/8", get).index, 3);
  EXPECT_THROW(parse_shard("auto", get), ftcmc::InputError);  // Kubernetes gives no count
  env = {{"AWS_BATCH_JOB_ARRAY_INDEX", "7"}};
  EXPECT_EQ(parse_shard("auto/8", get).index, 7);
  env.clear();
  EXPECT_THROW(parse_shard("auto", get), ftcmc::InputError);
  for (const char* bad : {"3", "3/3", "-1/3", "1.5/3", "a/b", "0/0"}) EXPECT_THROW(parse_shard(bad, get), ftcmc::InputError) << bad;
  EXPECT_EQ(shard_path("out/s{shard}.h5", ShardChoice{3, 16, ""}), "out/s03.h5");
  EXPECT_EQ(shard_path("s{shard}-{shard}", ShardChoice{3, 5, ""}), "s3-3");
  EXPECT_THROW(shard_range(3, ShardChoice{0, 4, ""}), ftcmc::InputError);
}

TEST(Shards, LauncherVariablesOffTheArrayAreRefusedNotRenumbered) {
  using namespace ftcmc::campaign;
  std::map<std::string, std::string> env;
  auto get = [&](const char* n) -> const char* {
    const auto it = env.find(n);
    return it == env.end() ? nullptr : it->second.c_str();
  };
  // A regular strided array: --array=0-4:2 is tasks 0, 2, 4.
  env = {{"SLURM_ARRAY_TASK_ID", "4"}, {"SLURM_ARRAY_TASK_MIN", "0"}, {"SLURM_ARRAY_TASK_MAX", "4"},
         {"SLURM_ARRAY_TASK_STEP", "2"}, {"SLURM_ARRAY_TASK_COUNT", "3"}};
  EXPECT_EQ(parse_shard("auto", get).index, 2);
  const std::vector<std::pair<std::map<std::string, std::string>, std::string>> bad = {
      {{{"SLURM_ARRAY_TASK_ID", "2"}, {"SLURM_ARRAY_TASK_MIN", "4"}, {"SLURM_ARRAY_TASK_COUNT", "3"}}, "below"},
      {{{"SLURM_ARRAY_TASK_ID", "5"}, {"SLURM_ARRAY_TASK_MIN", "0"}, {"SLURM_ARRAY_TASK_STEP", "2"}, {"SLURM_ARRAY_TASK_COUNT", "3"}},
       "not on the array's step"},
      {{{"SLURM_ARRAY_TASK_ID", "9"}, {"SLURM_ARRAY_TASK_MIN", "1"}, {"SLURM_ARRAY_TASK_MAX", "9"}, {"SLURM_ARRAY_TASK_COUNT", "3"}},
       "is not MIN..MAX:STEP"},  // --array=1,4,9: a list, not a range
      {{{"SLURM_ARRAY_TASK_ID", "7"}, {"SLURM_ARRAY_TASK_MIN", "0"}, {"SLURM_ARRAY_TASK_MAX", "5"}, {"SLURM_ARRAY_TASK_COUNT", "6"}},
       "above"},
      {{{"SLURM_ARRAY_TASK_ID", "1"}, {"SLURM_ARRAY_TASK_MIN", "0"}, {"SLURM_ARRAY_TASK_COUNT", "2"}, {"OMPI_COMM_WORLD_RANK", "1"},
        {"OMPI_COMM_WORLD_SIZE", "4"}},
       "OMPI_COMM_WORLD_SIZE"},
      {{{"FTCMC_SHARD_COUNT", "4"}}, "FTCMC_SHARD_INDEX"},
      {{{"SLURM_ARRAY_TASK_ID", "3"}, {"SLURM_ARRAY_TASK_MIN", "3"}, {"SLURM_ARRAY_TASK_COUNT", "-2"}}, "SLURM_ARRAY_TASK_COUNT"},
      {{{"OMPI_COMM_WORLD_RANK", "3"}, {"OMPI_COMM_WORLD_SIZE", "3"}}, "outside 0..2"},
  };
  for (const auto& [e, phrase] : bad) {
    env = e;
    try {
      const ShardChoice s = parse_shard("auto", get);
      ADD_FAILURE() << phrase << ": accepted as shard " << s.index << " of " << s.count;
    } catch (const ftcmc::InputError& err) {
      EXPECT_NE(std::string(err.what()).find(phrase), std::string::npos) << err.what();
      EXPECT_EQ(err.key(), "--shard");
    }
  }
}

TEST(Design, TheLhsPermutationIsOneForEverySizeAndKey) {
  // The permutation behind each LHS dimension: a bijection of [0, n) for sizes that are not powers
  // of two, different for different keys.
  for (std::uint64_t n : {1ULL, 2ULL, 3ULL, 7ULL, 64ULL, 1000ULL, 65537ULL})
    for (std::uint64_t key : {1ULL, 99ULL}) {
      std::vector<bool> hit(n, false);
      for (std::uint64_t k = 0; k < n; ++k) {
        const std::uint64_t p = permute(k, n, key);
        ASSERT_LT(p, n);
        EXPECT_FALSE(hit[p]) << n << " " << k;
        hit[p] = true;
      }
    }
  int same = 0;
  for (std::uint64_t k = 0; k < 1000; ++k) same += permute(k, 1000, 1) == permute(k, 1000, 2);
  EXPECT_LT(same, 20);  // about 1 of 1000 expected by chance
}

TEST(Design, SaltelliRowsAreAThenBThenAWithOneCoordinateFromB) {
  const std::size_t d = 3, N = 16, rows = saltelli_rows(d);
  const DesignSampler s(Design::Saltelli, 5, d, N * rows);
  for (std::uint64_t k = 0; k < N; ++k) {
    const auto A = s.point(k * rows), B = s.point(k * rows + 1);
    for (std::size_t j = 0; j < d; ++j) EXPECT_NE(A[j], B[j]);
    for (std::size_t i = 0; i < d; ++i) {
      const auto AB = s.point(k * rows + 2 + i);
      for (std::size_t j = 0; j < d; ++j) EXPECT_EQ(AB[j], j == i ? B[j] : A[j]) << k << " " << i << " " << j;
    }
  }
  // A and B are the two halves of one 2d-dimensional randomised Sobol point: nearly stratified (Boost
  // starts the sequence after its origin, so 16 points miss the net's exact balance by one).
  std::set<int> a0, b0;
  for (std::uint64_t k = 0; k < N; ++k) a0.insert(static_cast<int>(s.point(k * rows)[0] * N)), b0.insert(static_cast<int>(s.point(k * rows + 1)[0] * N));
  EXPECT_GE(a0.size(), N - 1);
  EXPECT_GE(b0.size(), N - 1);
}
