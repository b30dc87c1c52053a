// The HDF5 readers behind summary, replay and resume, fuzzed by structure: each input is a script of
// edits (fuzz_h5_edits.h) to a valid campaign file.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <optional>
#include <vector>

#include "post/replay.h"
#include "run/runner.h"
#include "fuzz_common.h"
#include "campaign/campaign_file.h"
#include "store/output.h"
#include "fuzz_h5_edits.h"

namespace {

std::string g_base;
ftcmc::campaign::CampaignSpec g_spec;

const char* kDatasets[] = {"/runs/run", "/runs/variant", "/runs/status", "/runs/status_name", "/runs/reason", "/runs/t_fail",
                           "/runs/safety_margin", "/runs/att_rms_phi", "/runs/faults.elevator.loe", "/runs/variant_name",
                           "/summary/variants", "/timeseries/index_run", "/timeseries/index_variant", "/timeseries/length",
                           "/timeseries/phi", "/timeseries/theta"};
const char* kAttributes[] = {"format_version", "runs", "complete", "hash", "campaign_effective", "scenario_text",
                             "aircraft_text", "kprime_text", "dispersed_keys", "variants", "created"};

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // The file every input edits: a tiny campaign of the shipped smoke file, flown once.
  g_base = "/tmp/ftcmc-fuzz-base-" + std::to_string(::getpid()) + ".h5";
  ftcmc::model::SourceCache cache;
  ftcmc::campaign::CampaignOverrides ov;
  ov.runs = 2;
  ov.sets = {{"output.histories", "all"}};
  g_spec = ftcmc::campaign::load_campaign(ftcmc::fuzz::data_dir() + "/smoke.ini", ov, &cache);
  ftcmc::campaign::RunnerOptions o;
  o.out = g_base;
  o.force = true;
  o.quiet = true;
  o.threads = 1;
  ftcmc::campaign::run_campaign(g_spec, o);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const std::string path = ftcmc::fuzz::scratch(".h5");
  std::filesystem::copy_file(g_base, path, std::filesystem::copy_options::overwrite_existing);
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0) std::abort();
    const int ops = in.ConsumeIntegralInRange(1, 6);
    for (int i = 0; i < ops && in.remaining_bytes() > 0; ++i) {
      if (in.ConsumeBool()) ftcmc::fuzz::replace_dataset(f, in.PickValueInArray(kDatasets), in);
      else ftcmc::fuzz::edit_attribute(f, in.PickValueInArray(kAttributes), in);
    }
    H5Fclose(f);
  }
  const long run = in.ConsumeIntegralInRange<long>(-1, 3);
  ftcmc::fuzz::expect_clean([&] { (void)ftcmc::campaign::read_summary(path); });
  ftcmc::fuzz::expect_clean([&] {
    ftcmc::campaign::H5CampaignStream src(path, g_spec);
    std::vector<ftcmc::campaign::RunRecord> recs;
    while (src.next(64, recs)) {
    }
  });
  ftcmc::fuzz::expect_clean([&] {
    if (run >= 0) (void)ftcmc::campaign::replay_run(path, run, std::nullopt);
  });
  std::filesystem::remove(path);
  return 0;
}
