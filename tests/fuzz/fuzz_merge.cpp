// merge's reader, fuzzed by structure: two shards of a tiny campaign, one or both edited
// (fuzz_h5_edits.h), given once, twice, alone or with a third file, are merged. Bad shards must be
// refused with InputError leaving no output and no temporary file; a merge that succeeds must give a
// complete file that summary reads, with a row for every run and variant.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "campaign/campaign_file.h"
#include "store/merge.h"
#include "run/runner.h"
#include "run/shard.h"
#include "store/summary.h"
#include "fuzz_common.h"
#include "fuzz_h5_edits.h"

namespace {

namespace fs = std::filesystem;

std::vector<std::string> g_shards;
long g_rows = 0;

const char* kDatasets[] = {"/runs/run", "/runs/variant", "/runs/status", "/runs/safety_margin", "/runs/faults.elevator.loe",
                           "/runs/reason", "/timeseries/index_run", "/timeseries/index_variant", "/timeseries/length",
                           "/timeseries/phi"};
const char* kAttributes[] = {"format_version", "runs", "complete", "hash", "schema_hash", "campaign_effective", "scenario_text",
                             "run_begin", "run_end", "shard_index", "shard_count", "variants", "dispersed_keys", "seed", "design",
                             "aircraft_text"};

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // One dispersed key: merge rebuilds the campaign (and probes its dispersions) for every input, so
  // a small campaign gives the fuzzer many more inputs per second.
  const std::string camp = "/tmp/ftcmc-fuzz-merge-" + std::to_string(::getpid()) + ".ini";
  ftcmc::fuzz::write_text(camp, "[campaign]\nscenario = " + ftcmc::fuzz::data_dir() +
                                    "/scenarios/paper.ini\nruns = 4\nseed = 7\ndesign = mc\nvariants = ndi, ndi_rbf_ndo\n"
                                    "[dispersions]\nfaults.elevator.loe = uniform(0, 0.8)\n[output]\nhistories = all\nlog_rate = 20\n");
  ftcmc::model::SourceCache cache;
  const auto spec = ftcmc::campaign::load_campaign(camp, {}, &cache);
  g_rows = spec.runs * static_cast<long>(spec.variants.size());
  for (int i = 0; i < 2; ++i) {
    ftcmc::campaign::RunnerOptions o;
    o.out = "/tmp/ftcmc-fuzz-shard" + std::to_string(i) + "-" + std::to_string(::getpid()) + ".h5";
    o.range = ftcmc::campaign::shard_range(spec.runs, ftcmc::campaign::ShardChoice{i, 2, "--shard"});
    o.force = true;
    o.quiet = true;
    o.threads = 1;
    ftcmc::campaign::run_campaign(spec, o);
    g_shards.push_back(o.out);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const fs::path dir = fs::temp_directory_path() / ("ftcmc-fuzz-merge-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<std::string> copies;
  for (int i = 0; i < 2; ++i) {
    copies.push_back((dir / ("s" + std::to_string(i) + ".h5")).string());
    fs::copy_file(g_shards[static_cast<std::size_t>(i)], copies.back());
  }
  const int edited = in.ConsumeIntegralInRange(0, 2);  // shard 0, shard 1, or both
  for (int i = 0; i < 2; ++i) {
    if (edited != 2 && edited != i) continue;
    const hid_t f = H5Fopen(copies[static_cast<std::size_t>(i)].c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0) std::abort();
    const int ops = in.ConsumeIntegralInRange(0, 5);
    for (int k = 0; k < ops && in.remaining_bytes() > 0; ++k) {
      if (in.ConsumeBool()) ftcmc::fuzz::replace_dataset(f, in.PickValueInArray(kDatasets), in);
      else ftcmc::fuzz::edit_attribute(f, in.PickValueInArray(kAttributes), in);
    }
    H5Fclose(f);
  }
  ftcmc::campaign::MergeOptions o;
  switch (in.ConsumeIntegralInRange(0, 3)) {
    case 0: o.inputs = copies; break;
    case 1: o.inputs = {dir.string()}; break;                   // the folder
    case 2: o.inputs = {copies[0]}; break;                      // a gap
    default: o.inputs = {copies[0], copies[1], copies[1]}; break;  // given twice
  }
  o.out = (dir / "merged.h5").string();
  o.command = "fuzz";
  bool merged = false;
  ftcmc::fuzz::expect_clean([&] {
    ftcmc::campaign::merge_shards(o);
    merged = true;
  });
  if (merged) {
    // What merge wrote must be the whole campaign, readable as such.
    const auto s = ftcmc::campaign::read_summary(o.out);
    if (!s.complete || s.rows != g_rows) {
      std::fprintf(stderr, "fuzz: merge wrote a file of %ld rows, complete %d\n", s.rows, s.complete ? 1 : 0);
      std::abort();
    }
  } else if (fs::exists(o.out)) {
    std::fprintf(stderr, "fuzz: a refused merge left its output\n");
    std::abort();
  }
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos || e.path().extension() == ".lock") {
      std::fprintf(stderr, "fuzz: merge left %s\n", e.path().c_str());
      std::abort();
    }
  fs::remove_all(dir);
  return 0;
}
