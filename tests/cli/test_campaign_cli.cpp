// The campaign contract: identical results for any thread count and across kill -9 / SIGINT plus
// --resume, replay reproduces a row, bad campaign files are refused with nothing written.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <chrono>
#include <sstream>
#include <vector>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "io/hdf5_file.h"
#include "support/run_cli.h"

namespace fs = std::filesystem;

namespace {

using Out = ftcmc::test::CliOut;
Out sh(const std::string& args) { return ftcmc::test::run_ftcmc(args); }

std::string tmp(const std::string& n) { return ::testing::TempDir() + "/" + n; }
std::string data(const std::string& n) { return std::string(FTCMC_TEST_DATA_DIR) + "/" + n; }

bool is_string_field(const std::string& n) { return n == "variant_name" || n == "status_name" || n == "reason"; }

// Every /runs column except the measured wall time, and the retained histories.
void expect_same_runs(const std::string& a, const std::string& b) {
  const auto names = ftcmc::io::h5_list(a, "/runs");
  ASSERT_EQ(names, ftcmc::io::h5_list(b, "/runs"));
  ASSERT_FALSE(names.empty());
  for (const auto& n : names) {
    if (n == "wall_time") continue;
    const std::string p = "/runs/" + n;
    if (is_string_field(n)) {
      EXPECT_EQ(ftcmc::io::h5_read_string_dataset(a, p), ftcmc::io::h5_read_string_dataset(b, p)) << n;
    } else {
      const auto x = ftcmc::io::h5_read_dataset(a, p), y = ftcmc::io::h5_read_dataset(b, p);
      ASSERT_EQ(x.size(), y.size()) << n;
      for (std::size_t i = 0; i < x.size(); ++i)
        EXPECT_TRUE(x[i] == y[i] || (std::isnan(x[i]) && std::isnan(y[i]))) << n << "[" << i << "]";
    }
  }
  EXPECT_EQ(ftcmc::io::h5_read_int_dataset(a, "/timeseries/index_run"), ftcmc::io::h5_read_int_dataset(b, "/timeseries/index_run"));
  EXPECT_EQ(ftcmc::io::h5_read_string_attribute(a, "/", "complete"), "1");
  EXPECT_EQ(ftcmc::io::h5_read_string_attribute(b, "/", "complete"), "1");
}

// Starts the campaign in a child, sends `sig` once its journal holds a few records.
int run_and_signal(const std::string& args, const std::string& journal, int sig) {
  std::vector<std::string> words{FTCMC_CLI};
  std::istringstream ws(args);
  for (std::string w; ws >> w;) words.push_back(w);
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {  // the binary itself, so that the signal reaches it and nothing else
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    dup2(devnull, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
    std::error_code ec;
    if (fs::exists(journal, ec) && fs::file_size(journal, ec) > 4000) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, sig);
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

// Four of the campaign's laws keep the cost where it was when it flew four.
const std::string kCampaign = "paper_robustness --runs 24 --set output.histories=failures,first:2 --set campaign.variants=ndi,ndi_rbf_ndo,indi,indi_ndo";

}  // namespace

TEST(CampaignCli, SameResultsOnOneAndTwoThreads) {
  const std::string a = tmp("c_t1.h5"), b = tmp("c_t2.h5");
  ASSERT_EQ(sh("campaign smoke --out " + a + " --threads 1 --force --quiet").code, 0);
  ASSERT_EQ(sh("campaign smoke --out " + b + " --threads 2 --force --quiet").code, 0);
  expect_same_runs(a, b);
  EXPECT_FALSE(fs::exists(a + ".journal"));  // removed once complete
}

TEST(CampaignCli, KillNineThenResumeMatchesACleanRun) {
  const std::string clean = tmp("c_clean.h5"), killed = tmp("c_killed.h5");
  ASSERT_EQ(sh("campaign " + kCampaign + " --out " + clean + " --force --quiet").code, 0);
  fs::remove(killed);
  fs::remove(killed + ".journal");
  const int st = run_and_signal("campaign " + kCampaign + " --out " + killed + " --quiet", killed + ".journal", SIGKILL);
  EXPECT_EQ(st, 128 + SIGKILL);
  ASSERT_TRUE(fs::exists(killed + ".journal"));
  EXPECT_FALSE(fs::exists(killed));  // killed before assembly
  EXPECT_EQ(sh("campaign " + kCampaign + " --out " + killed + " --quiet").code, 2);  // refuses without --resume
  ASSERT_EQ(sh("campaign " + kCampaign + " --out " + killed + " --resume --quiet --threads 1").code, 0);
  expect_same_runs(clean, killed);
  EXPECT_EQ(ftcmc::io::h5_read_string_attribute(clean, "/", "hash"), ftcmc::io::h5_read_string_attribute(killed, "/", "hash"));
}

TEST(CampaignCli, InterruptLeavesAResumableFile) {
  const std::string clean = tmp("c_clean2.h5"), part = tmp("c_int.h5");
  ASSERT_EQ(sh("campaign " + kCampaign + " --out " + clean + " --force --quiet").code, 0);
  fs::remove(part);
  fs::remove(part + ".journal");
  const int st = run_and_signal("campaign " + kCampaign + " --out " + part + " --quiet", part + ".journal", SIGINT);
  EXPECT_EQ(st, 130);
  ASSERT_TRUE(fs::exists(part));
  EXPECT_EQ(ftcmc::io::h5_read_string_attribute(part, "/", "complete"), "0");
  EXPECT_LT(ftcmc::io::h5_read_int_dataset(part, "/runs/run").size(), 24u * 4);
  ASSERT_EQ(sh("campaign " + kCampaign + " --out " + part + " --resume --quiet").code, 0);
  expect_same_runs(clean, part);
  // Resuming a complete file changes nothing.
  EXPECT_EQ(sh("campaign " + kCampaign + " --out " + part + " --resume").code, 0);
}

TEST(CampaignCli, ReplayReproducesTheRow) {
  const std::string out = tmp("c_replay.h5");
  ASSERT_EQ(sh("campaign smoke --out " + out + " --force --quiet").code, 0);
  const auto status = ftcmc::io::h5_read_int_dataset(out, "/runs/status");
  const auto run = ftcmc::io::h5_read_int_dataset(out, "/runs/run");
  const auto names = ftcmc::io::h5_read_string_dataset(out, "/runs/variant_name");
  bool failed_seen = false, ok_seen = false;
  for (std::size_t i = 0; i < status.size() && !(failed_seen && ok_seen); ++i) {
    bool& seen = status[i] ? failed_seen : ok_seen;
    if (seen) continue;
    seen = true;
    const std::string rp = tmp("c_replayed.h5");
    const Out r = sh("replay " + out + " --run " + std::to_string(run[i]) + " --variant " + names[i] + " --out " + rp + " --force");
    EXPECT_EQ(r.code, 0) << r.text;
    EXPECT_NE(r.text.find("bit-identical"), std::string::npos) << r.text;
    EXPECT_TRUE(ftcmc::io::h5_has_object(rp, "/timeseries/phi"));
  }
  EXPECT_TRUE(failed_seen && ok_seen);
  const Out s = sh("summary " + out + " --json");
  EXPECT_EQ(s.code, 0);
  EXPECT_NE(s.text.find("failure_rate_ci95"), std::string::npos);
  EXPECT_NE(s.text.find("mcnemar_p"), std::string::npos);
}

TEST(CampaignCli, BadCampaignFilesAreRefusedAndNothingIsWritten) {
  const std::string scen = data("scenarios/paper.ini");
  const std::string good = "[campaign]\nscenario = " + scen + "\nruns = 4\nseed = 1\ndesign = mc\nvariants = ndi\n\n[dispersions]\n";
  struct Bad {
    const char* name;
    std::string text;
    const char* key;
    int line;
  };
  const Bad cases[] = {
      {"unknown key", good + "faults.elevator.loe = uniform(0, 0.5)\n[campaign]\nthreads = 2\n", "campaign.threads", 11},
      {"bad syntax", good + "faults.elevator.loe uniform(0, 0.5)\n", "", 9},
      {"misspelled distribution", good + "faults.elevator.loe = unifrom(0, 0.5)\n", "dispersions.faults.elevator.loe", 9},
      {"reversed bounds", good + "faults.elevator.loe = uniform(0.5, 0.1)\n", "dispersions.faults.elevator.loe", 9},
      {"NaN", good + "faults.elevator.loe = uniform(0, nan)\n", "dispersions.faults.elevator.loe", 9},
      {"LoE >= 1", good + "faults.elevator.loe = uniform(0, 1.2)\n", "dispersions.faults.elevator.loe", 9},
      {"unknown scenario key", good + "faults.elevator.lo = uniform(0, 0.5)\n", "dispersions.faults.elevator.lo", 9},
      {"negative count", "[campaign]\nscenario = " + scen + "\nruns = -3\nseed = 1\ndesign = mc\nvariants = ndi\n", "campaign.runs", 3},
      {"missing scenario", "[campaign]\nscenario = /nonexistent/x.ini\nruns = 3\nseed = 1\ndesign = mc\nvariants = ndi\n", "campaign.scenario", 2},
      {"bad variant", "[campaign]\nscenario = " + scen + "\nruns = 3\nseed = 1\ndesign = mc\nvariants = ndi, pid\n", "campaign.variants", 6},
      {"bad design", "[campaign]\nscenario = " + scen + "\nruns = 3\nseed = 1\ndesign = grid\nvariants = ndi\n", "campaign.design", 5},
      // A law the campaign lists, not the scenario's own, that cannot fly at the rate: INDI's filter.
      {"INDI at 40 Hz", "[campaign]\nscenario = " + scen + "\nruns = 3\nseed = 1\ndesign = mc\nvariants = ndi, indi\n[simulation]\ncontrol_rate = 40\nlog_rate = 40\n",
       "simulation.control_rate", 8},
      {"INDI at a dispersed rate", "[campaign]\nscenario = " + scen + "\nruns = 4\nseed = 1\ndesign = mc\nvariants = ndi_rbf_ndo, indi_ndo\n\n[dispersions]\n"
       "simulation.control_rate = uniform(30, 200)\n[simulation]\nlog_rate = 30\n", "dispersions.simulation.control_rate", 9},
  };
  for (const Bad& c : cases) {
    const std::string path = tmp("bad_campaign.ini"), out = tmp("bad_out.h5");
    std::ofstream(path) << c.text;
    fs::remove(out);
    const Out r = sh("campaign " + path + " --out " + out);
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.text;
    EXPECT_NE(r.text.find(path + ":" + std::to_string(c.line)), std::string::npos) << c.name << ": " << r.text;
    if (*c.key) {
      EXPECT_NE(r.text.find(c.key), std::string::npos) << c.name << ": " << r.text;
    }
    EXPECT_FALSE(fs::exists(out)) << c.name;
    EXPECT_FALSE(fs::exists(out + ".journal")) << c.name;
  }
  // An unwritable output.
  const Out r = sh("campaign smoke --out /nonexistent/dir/out.h5");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.text.find("--out"), std::string::npos) << r.text;
  // An existing output without --resume or --force.
  const std::string out = tmp("exists.h5");
  std::ofstream(out) << "x";
  EXPECT_EQ(sh("campaign smoke --out " + out).code, 2);
}

TEST(CampaignCli, SolverFailuresAreResultsNotCrashes) {
  const std::string path = tmp("slow_campaign.ini"), out = tmp("slow.h5");
  std::ofstream(path) << "[campaign]\nscenario = " << data("scenarios/paper.ini")
                      << "\nruns = 4\nseed = 3\ndesign = lhs\nvariants = ndi\n\n[dispersions]\ntrim.airspeed = uniform(6, 30)\n";
  const Out r = sh("campaign " + path + " --out " + out + " --force --quiet");
  ASSERT_EQ(r.code, 0) << r.text;
  const auto st = ftcmc::io::h5_read_string_dataset(out, "/runs/status_name");
  const auto reason = ftcmc::io::h5_read_string_dataset(out, "/runs/reason");
  int solver = 0;
  for (std::size_t i = 0; i < st.size(); ++i)
    if (st[i] == "solver_failure") {
      ++solver;
      EXPECT_NE(reason[i].find("no trim"), std::string::npos) << reason[i];
    }
  EXPECT_GE(solver, 1);  // the LHS puts one run in each quarter of [6, 30]: the lowest cannot trim
}
