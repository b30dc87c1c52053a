// The CLI contract: other tools script against these names and exit codes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/hdf5_file.h"
#include "support/run_cli.h"

namespace {

using CliRun = ftcmc::test::CliOut;
CliRun cli(const std::string& args) { return ftcmc::test::run_ftcmc(args); }

std::string tmp(const std::string& name) { return ::testing::TempDir() + "/" + name; }

}  // namespace

TEST(Cli, VersionAndHelp) {
  EXPECT_EQ(cli("--version").code, 0);
  EXPECT_NE(cli("--version").text.find("ftcmc "), std::string::npos);
  const CliRun h = cli("--help");
  EXPECT_EQ(h.code, 0);
  for (const char* c : {"trim", "eval", "simulate"}) EXPECT_NE(h.text.find(c), std::string::npos);
  EXPECT_EQ(cli("trim --help").code, 0);
  EXPECT_EQ(cli("bogus").code, 2);
  EXPECT_EQ(cli("").code, 2);
}

TEST(Cli, TrimJsonKeys) {
  const CliRun r = cli("trim --aircraft aerosonde_mavsim --airspeed 25 --json");
  ASSERT_EQ(r.code, 0) << r.text;
  for (const char* k : {"\"Va\"", "\"alpha\"", "\"beta\"", "\"phi\"", "\"theta\"", "\"delta_e\"", "\"delta_a\"",
                        "\"delta_r\"", "\"delta_t\"", "\"residual\""})
    EXPECT_NE(r.text.find(k), std::string::npos) << k;
  const CliRun stall = cli("trim --aircraft aerosonde --airspeed 8");
  EXPECT_EQ(stall.code, 2);
  EXPECT_NE(stall.text.find("no trim"), std::string::npos) << stall.text;
}

TEST(Cli, EvalJsonKeys) {
  const CliRun r = cli("eval --aircraft aerosonde_mavsim --state 0,0,-100,25,0,0,0,0,0,0,0,0 --controls -0.2,0,0.005,0.5 --json");
  ASSERT_EQ(r.code, 0) << r.text;
  for (const char* k : {"\"forces\"", "\"moments\"", "\"airdata\"", "\"derivatives\"", "\"Va\"", "\"alpha\"", "\"beta\"",
                        "\"pn\"", "\"psi\"", "\"r\""})
    EXPECT_NE(r.text.find(k), std::string::npos) << k;
  EXPECT_NE(r.text.find("-12.1097170010065"), std::string::npos) << r.text;  // mavsim fx
  EXPECT_EQ(cli("eval --state 1,2,3 --controls 0,0,0,0").code, 2);
}

TEST(Cli, BadAircraftFileGivesExit2WithFileLineKey) {
  const std::string path = tmp("cli_bad.ini");
  std::ifstream src(std::string(FTCMC_TEST_DATA_DIR) + "/aircraft/aerosonde.ini");
  std::string text((std::istreambuf_iterator<char>(src)), std::istreambuf_iterator<char>());
  text.replace(text.find("mass    = 13.5"), 14, "mass    = lots");
  std::ofstream(path) << text;
  const CliRun r = cli("trim --aircraft " + path + " --airspeed 25");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.text.find(path + ":8"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("aircraft.mass"), std::string::npos) << r.text;
  const CliRun s = cli("trim --airspeed 25 --set aircraft.mass=31.5 --json");
  EXPECT_EQ(s.code, 0) << s.text;
  EXPECT_EQ(cli("trim --airspeed 25 --set nosuch.key=1").code, 2);
}

TEST(Cli, SimulateWritesHdf5AndCsvAndRefusesToOverwrite) {
  const std::string csv_in = tmp("cli_inputs.csv");
  std::ofstream(csv_in) << "t,delta_e,delta_a,delta_r,delta_t\n0,0,0,0,0\n1,-0.05,0,0,0\n1.5,0,0,0,0\n";
  const std::string out = tmp("cli_sim.h5"), csv = tmp("cli_sim.csv");
  std::filesystem::remove(out);
  const std::string args = "simulate --aircraft aerosonde --trim-airspeed 25 --relative-inputs --inputs " + csv_in +
                           " --duration 3 --out " + out + " --csv " + csv;
  const CliRun r = cli(args);
  ASSERT_EQ(r.code, 0) << r.text;
  for (const char* ch : {"time", "pn", "pe", "pd", "u", "v", "w", "phi", "theta", "psi", "p", "q", "r", "Va", "alpha",
                         "beta", "delta_e", "delta_a", "delta_r", "delta_t"}) {
    const std::string ds = std::string("/timeseries/") + ch;
    ASSERT_TRUE(ftcmc::io::h5_has_object(out, ds)) << ds;
    EXPECT_FALSE(ftcmc::io::h5_read_string_attribute(out, ds, "units").empty()) << ds;
    EXPECT_FALSE(ftcmc::io::h5_read_string_attribute(out, ds, "long_name").empty()) << ds;
  }
  EXPECT_EQ(ftcmc::io::h5_read_dataset(out, "/timeseries/time").size(), 601u);
  EXPECT_TRUE(std::filesystem::exists(csv));
  const CliRun again = cli(args);
  EXPECT_EQ(again.code, 2);
  EXPECT_NE(again.text.find("--force"), std::string::npos);
  EXPECT_EQ(cli(args + " --force --integrator cvode").code, 0);
}

TEST(Cli, SimulateRejectsBadInputsWithoutWriting) {
  const std::string csv_in = tmp("cli_bad_inputs.csv");
  std::ofstream(csv_in) << "t,delta_e,delta_a,delta_r,delta_t\n0,0,0,0,0.5\n1,zero,0,0,0.5\n";
  const std::string out = tmp("cli_never.h5");
  std::filesystem::remove(out);
  const CliRun r = cli("simulate --trim-airspeed 25 --inputs " + csv_in + " --duration 2 --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.text.find(csv_in + ":3"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("delta_e"), std::string::npos) << r.text;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(cli("simulate --trim-airspeed 25 --inputs " + csv_in + " --duration 2 --out " + out + " --integrator euler").code, 2);
}

// Every registered law is listed and benchmarked by name: its own cost apart from the plant's, and
// no heap allocation in its step; an unknown name is exit 2 naming the option.
TEST(Cli, ControllersAndBenchPerLaw) {
  const CliRun list = cli("controllers --json");
  ASSERT_EQ(list.code, 0) << list.text;
  for (const char* n : {"\"ndi\"", "\"ndi_rbf_ndo\"", "\"ndi_rbf_ndo_ext\"", "\"indi\"", "\"indi_ndo\""})
    EXPECT_NE(list.text.find(n), std::string::npos) << n;
  for (const char* v : {"indi_ndo", "ndi"}) {
    const CliRun b = cli(std::string("bench --variant ") + v + " --runs 2 --threads 2 --json");
    ASSERT_EQ(b.code, 0) << b.text;
    EXPECT_NE(b.text.find(std::string("\"variant\": \"") + v + "\""), std::string::npos) << b.text;
#if !defined(__SANITIZE_ADDRESS__)  // a sanitizer build does not count allocations (null)
    EXPECT_NE(b.text.find("\"law_allocations_per_update\": 0,"), std::string::npos) << b.text;
#else
    EXPECT_NE(b.text.find("\"law_allocations_per_update\": null,"), std::string::npos) << b.text;
#endif
    EXPECT_NE(b.text.find("\"paper_run\": \"ok\""), std::string::npos) << b.text;
    for (const char* k : {"\"law_ns_per_update\"", "\"plant_ns_per_period\"", "\"ns_per_step\"", "\"campaign_sims_per_s\""})
      EXPECT_NE(b.text.find(k), std::string::npos) << k;
  }
  const CliRun bad = cli("bench --variant pid");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.text.find("--variant"), std::string::npos) << bad.text;
}
