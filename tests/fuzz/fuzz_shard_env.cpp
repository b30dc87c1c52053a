// --shard's parser over any environment a launcher could leave: every variable it reads, set to a
// number, a sign, garbage or nothing, with any --shard text. It must refuse (InputError naming
// --shard) or give 0 <= index < count; the range of that shard must lie in the campaign, and the
// {shard} pattern must give a path without the placeholder.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdlib>
#include <map>
#include <string>

#include "run/shard.h"
#include "fuzz_common.h"

namespace {

const char* kNames[] = {"FTCMC_SHARD_INDEX", "FTCMC_SHARD_COUNT", "SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN",
                        "SLURM_ARRAY_TASK_MAX", "SLURM_ARRAY_TASK_STEP", "SLURM_ARRAY_TASK_COUNT", "SLURM_PROCID", "SLURM_NTASKS",
                        "OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE", "PMI_RANK", "PMI_SIZE", "PMIX_RANK",
                        "AWS_BATCH_JOB_ARRAY_INDEX", "JOB_COMPLETION_INDEX"};

std::string value(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 5)) {
    case 0: return std::to_string(in.ConsumeIntegralInRange<long long>(-3, 20));
    case 1: return std::to_string(in.ConsumeIntegral<long long>());
    case 2: return "";
    case 3: return in.PickValueInArray({"1e3", "0x10", " 2", "2 ", "+3", "-0", "07", "1.0", "nan"});
    default: return in.ConsumeRandomLengthString(12);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  std::map<std::string, std::string> env;
  const int n = in.ConsumeIntegralInRange(0, 8);
  for (int i = 0; i < n; ++i) env[in.PickValueInArray(kNames)] = value(in);
  std::string text;
  switch (in.ConsumeIntegralInRange(0, 3)) {
    case 0: text = "auto"; break;
    case 1: text = "auto/" + value(in); break;
    case 2: text = value(in) + "/" + value(in); break;
    default: text = in.ConsumeRandomLengthString(16);
  }
  const long runs = in.ConsumeIntegralInRange<long>(1, 100000000);
  auto get = [&](const char* name) -> const char* {
    const auto it = env.find(name);
    return it == env.end() ? nullptr : it->second.c_str();
  };
  ftcmc::fuzz::expect_clean([&] {
    ftcmc::campaign::ShardChoice s;
    try {
      s = ftcmc::campaign::parse_shard(text, get);
    } catch (const ftcmc::InputError& e) {
      if (e.key() != "--shard") std::abort();
      throw;
    }
    if (!(s.count >= 1 && s.index >= 0 && s.index < s.count)) {
      std::fprintf(stderr, "fuzz: shard %d of %d accepted\n", s.index, s.count);
      std::abort();
    }
    const ftcmc::campaign::RunRange r = ftcmc::campaign::shard_range(runs, s);
    if (!(r.begin >= 0 && r.begin < r.end && r.end <= runs)) {
      std::fprintf(stderr, "fuzz: shard %d of %d of %ld runs gave %ld..%ld\n", s.index, s.count, runs, r.begin, r.end);
      std::abort();
    }
    if (ftcmc::campaign::shard_path("o-{shard}.h5", s).find("{shard}") != std::string::npos) std::abort();
  });
  return 0;
}
