// Hostile use of the CLI, family by family: bad input is refused with exit code 2, the key and no
// file left behind; a full disk, a second writer, a damaged journal, --force at the wrong target and
// repeated signals never crash, never leave a file that lies, and never lose a completed run.
#include <gtest/gtest.h>
#include <sys/mount.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "io/hdf5_file.h"
#include "support/process.h"
#include "util/rng.h"

namespace fs = std::filesystem;
using ftcmc::test::Folder;
using ftcmc::test::run;

namespace {

std::string data(const std::string& n) { return std::string(FTCMC_TEST_DATA_DIR) + "/" + n; }

// Every /runs column but the measured wall time, and the retained histories' index.
void expect_same_runs(const std::string& a, const std::string& b) {
  namespace io = ftcmc::io;
  const auto names = io::h5_list(a, "/runs");
  ASSERT_EQ(names, io::h5_list(b, "/runs"));
  for (const auto& n : names) {
    if (n == "wall_time" || n == "variant_name" || n == "status_name" || n == "reason") continue;
    const auto x = io::h5_read_dataset(a, "/runs/" + n), y = io::h5_read_dataset(b, "/runs/" + n);
    ASSERT_EQ(x.size(), y.size()) << n;
    for (std::size_t i = 0; i < x.size(); ++i) EXPECT_TRUE(x[i] == y[i] || (std::isnan(x[i]) && std::isnan(y[i]))) << n << "[" << i << "]";
  }
  EXPECT_EQ(io::h5_read_string_dataset(a, "/runs/reason"), io::h5_read_string_dataset(b, "/runs/reason"));
  EXPECT_EQ(io::h5_read_int_dataset(a, "/timeseries/index_run"), io::h5_read_int_dataset(b, "/timeseries/index_run"));
  EXPECT_EQ(io::h5_read_string_attribute(a, "/", "complete"), "1");
  EXPECT_EQ(io::h5_read_string_attribute(b, "/", "complete"), "1");
}

// Four of the campaign's laws (the paper's, its ablation without learning, INDI with and without the
// NDO) keep these tests' cost where it was when the campaign flew four.
const std::vector<std::string> kCampaign = {"paper_robustness", "--runs", "150", "--set", "output.histories=failures,first:2",
                                            "--set", "campaign.variants=ndi,ndi_rbf_ndo,indi,indi_ndo", "--quiet"};
std::vector<std::string> campaign_args(const std::string& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> a{"campaign"};
  a.insert(a.end(), kCampaign.begin(), kCampaign.end());
  a.push_back("--out");
  a.push_back(out);
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

// The clean reference run, flown once for the whole file.
const std::string& clean_reference() {
  static const std::string path = [] {
    // One per test process: ctest runs the tests of this file in parallel processes.
    const std::string p = ::testing::TempDir() + "/reliability_clean-" + std::to_string(getpid()) + ".h5";
    const auto r = run(campaign_args(p, {"--force"}));
    if (r.code != 0) ADD_FAILURE() << r.text;
    return p;
  }();
  return path;
}

}  // namespace

TEST(Reliability, BadInputIsRefusedWithTheKeyAndNothingIsLeft) {
  struct Case {
    std::vector<std::string> args;
    const char* phrase;
  };
  const std::string scen = data("scenarios/paper.ini");
  const std::vector<Case> cases = {
      // whole numbers that a cast would have bent, and a kernel count that overflowed
      {{"simulate", "paper", "--out", "o.h5", "--set", "rbf.input=command_rate", "--set", "rbf.centres=65536"}, "key 'rbf.centres': must be a whole number in [1, 32]"},
      {{"campaign", "smoke", "--out", "o.h5", "--set", "rbf.input=command_rate", "--set", "rbf.centres=65536"}, "key 'rbf.centres'"},
      {{"simulate", "paper", "--out", "o.h5", "--set", "simulation.plant_steps=1.5"}, "key 'simulation.plant_steps': must be a whole number"},
      {{"simulate", "paper", "--out", "o.h5", "--set", "simulation.plant_steps=0.5"}, "key 'simulation.plant_steps'"},
      {{"simulate", "paper", "--out", "o.h5", "--set", "simulation.plant_steps=1e12"}, "key 'simulation.plant_steps'"},
      {{"simulate", "paper", "--out", "o.h5", "--set", "rbf.centres=1e10"}, "key 'rbf.centres'"},
      {{"simulate", "paper", "--out", "o.h5", "--set", "seeds.seed=1e30"}, "key 'seeds.seed': must be a whole number"},
      {{"campaign", "smoke", "--out", "o.h5", "--seed", "1e30"}, "key '--seed': must be a whole number"},
      {{"campaign", "smoke", "--out", "o.h5", "--runs", "2147483647"}, "[1, 100000000]"},
      {{"campaign", "smoke", "--out", "o.h5", "--threads", "-1"}, "key '--threads'"},
      // control characters that would have changed the stored campaign text
      {{"campaign", "smoke", "--out", "o.h5", "--set", "scenario.name=a\n[failure]"}, "control character"},
      {{"campaign", "smoke", "--out", "o.h5", "--set", "scenario.name=a#b"}, "'#' in a value"},
      // non-finite and out-of-range numbers
      {{"eval", "--state", "0,0,-100,25,0,0,0,0,0,0,0,0", "--controls", "0,0,0,0.5", "--eta-ice", "nan"}, "key '--eta-ice': not a finite number"},
      {{"eval", "--state", "0,0,-100,25,0,0,0,0,0,0,0,0", "--controls", "0,0,0,0.5", "--eta-ice", "inf"}, "key '--eta-ice'"},
      {{"eval", "--state", "0,0,-100,25,0,0,0,0,0,0,0,0", "--controls", "0,0,0,0.5", "--eta-ice", "-5"}, "key '--eta-ice': must be in [0, 1]"},
      {{"trim", "--airspeed", "25", "--radius", "nan"}, "key '--radius'"},
      {{"trim", "--airspeed", "25", "--set", "aircraft.mass=1e308"}, "key 'aircraft.mass': must be at most"},
      {{"simulate", "paper", "--out", "o.h5", "--set", "aircraft.mass=1e308"}, "key 'aircraft.mass'"},
      // a history too big for memory, refused up front with its size
      {{"simulate", "paper", "--out", "o.h5", "--set", "simulation.duration=1e6"}, "MB of history"},
      {{"simulate", "paper", "--out", "o.h5", "--set", "simulation.duration=1e9"}, "key 'simulation.duration': must be in (0, "},
      {{"campaign", "smoke", "--out", "o.h5", "--set", "simulation.duration=1e6", "--set", "output.log_rate=200"}, "MB of history"},
      // campaign nonsense
      {{"campaign", "smoke", "--out", "o.h5", "--set", "campaign.variants=ndi,,ndi_rbf"}, "two commas in a row"},
      {{"campaign", "smoke", "--out", "o.h5", "--set", "dispersions.faults.pitot.mode=choice(none, none)"}, "listed twice"},
      {{"campaign", "smoke", "--out", "o.h5", "--set", "faults.elevator.loe=0.3"}, "either set or dispersed"},
      {{"campaign", "smoke", "--out", "o.h5", "--set", "dispersions.faults.elevator.loe_end=uniform(12, 30)", "--set",
        "dispersions.faults.elevator.loe_onset=uniform(5, 20)"}, "narrow them so that every draw is valid"},
      {{"campaign", "smoke", "--out", "o.h5", "--set", "dispersions.failure.airspeed_min=uniform(10, 30)", "--set",
        "dispersions.failure.airspeed_max=uniform(20, 40)"}, "failure.airspeed_max"},
      // messages
      {{"campaign", "x.ini", "--out", "o.h5"}, "x.ini: no such campaign file"},
      {{"summary", "missing.h5"}, "no such file"},
  };
  for (const Case& c : cases) {
    Folder dir("bad");
    const auto r = run(c.args, dir.path());
    std::string shown;
    for (const auto& a : c.args) shown += a + " ";
    EXPECT_EQ(r.code, 2) << shown << "\n" << r.text;
    EXPECT_NE(r.text.find(c.phrase), std::string::npos) << shown << "\n" << r.text;
    EXPECT_EQ(r.text.find(".ini.ini"), std::string::npos) << r.text;
    EXPECT_EQ(r.text.find("--set: key 'aircraft.mass': --set"), std::string::npos) << r.text;
    EXPECT_TRUE(dir.names().empty()) << shown << ": left " << *dir.names().begin();
  }
}

TEST(Reliability, BinaryGarbageIsNeverEchoedRaw) {
  Folder dir("garbage");
  std::string junk = "[campaign]\nrun\x01\x02\x1b[31ms = 4\n";
  for (int i = 0; i < 64; ++i) junk += static_cast<char>(0x80 + i);
  std::ofstream(dir / "junk.ini", std::ios::binary) << junk;
  std::ofstream(dir / "junk.h5", std::ios::binary) << junk;
  for (const auto& args : {std::vector<std::string>{"campaign", "junk.ini", "--out", "o.h5"}, std::vector<std::string>{"summary", "junk.h5"},
                           std::vector<std::string>{"simulate", "junk.ini", "--out", "o.h5"}}) {
    const auto r = run(args, dir.path());
    EXPECT_EQ(r.code, 2) << r.text;
    for (char ch : r.text) EXPECT_TRUE(ch == '\n' || (ch >= 0x20 && ch < 0x7f)) << "raw byte " << static_cast<int>(static_cast<unsigned char>(ch));
  }
  EXPECT_EQ(dir.names(), (std::set<std::string>{"junk.h5", "junk.ini"}));
}

TEST(Reliability, ForceNeverReplacesAFolderADeviceOrAnInput) {
  Folder dir("force");
  fs::create_directory(dir / "empty_folder");
  fs::copy_file(data("smoke.ini"), dir / "mine.ini");
  {
    std::ifstream in(dir / "mine.ini");
    std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    t.replace(t.find("scenarios/paper.ini"), 19, data("scenarios/paper.ini"));
    std::ofstream(dir / "mine.ini") << t;
  }
  fs::copy_file(data("scenarios/paper.ini"), dir / "scen.ini");
  const auto before = fs::file_size(dir / "mine.ini");
  struct Case {
    std::vector<std::string> args;
    const char* phrase;
  };
  const std::vector<Case> cases = {
      {{"campaign", "smoke", "--out", "empty_folder", "--force"}, "not a regular file"},
      {{"simulate", "paper", "--out", "empty_folder", "--force"}, "not a regular file"},
      {{"campaign", "mine.ini", "--out", "mine.ini", "--force"}, "is an input of this command"},
      {{"simulate", "scen.ini", "--out", "scen.ini", "--force"}, "is an input of this command"},
      {{"campaign", "smoke", "--out", "/dev/full", "--force"}, "not a regular file"},
  };
  for (const Case& c : cases) {
    const auto r = run(c.args, dir.path());
    EXPECT_EQ(r.code, 2) << r.text;
    EXPECT_NE(r.text.find(c.phrase), std::string::npos) << r.text;
  }
  EXPECT_TRUE(fs::is_directory(dir / "empty_folder"));
  EXPECT_EQ(fs::file_size(dir / "mine.ini"), before);
  EXPECT_TRUE(fs::is_character_file("/dev/full"));
  // replay --out its own input
  ASSERT_EQ(run({"campaign", "smoke", "--out", "c.h5", "--quiet"}, dir.path()).code, 0);
  const auto size = fs::file_size(dir / "c.h5");
  const auto r = run({"replay", "c.h5", "--run", "1", "--out", "c.h5", "--force"}, dir.path());
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_EQ(fs::file_size(dir / "c.h5"), size);
}

TEST(Reliability, ASecondWriterIsRefusedAtOnceAndTheFileHoldsEveryRow) {
  // Two campaigns on one output at once, both with --force: one runs, the other is refused before it
  // touches anything, and the file written has every (run, variant) once.
  for (int trial = 0; trial < 3; ++trial) {
    Folder dir("concurrent");
    const pid_t a = ftcmc::test::start(campaign_args("R.h5", {"--force"}), dir.path(), dir / "a.log");
    if (trial > 0) ftcmc::test::wait_for_size(dir / "R.h5.journal", 2000);
    const pid_t b = ftcmc::test::start(campaign_args("R.h5", {"--force"}), dir.path(), dir / "b.log");
    const int ca = ftcmc::test::wait_for(a), cb = ftcmc::test::wait_for(b);
    EXPECT_TRUE((ca == 0 && cb == 2) || (ca == 2 && cb == 0)) << "trial " << trial << ": " << ca << ", " << cb;
    expect_same_runs(clean_reference(), dir / "R.h5");
    EXPECT_FALSE(fs::exists(dir / "R.h5.lock"));
    EXPECT_FALSE(fs::exists(dir / "R.h5.journal"));
  }
}

TEST(Reliability, OnlyTheTemporaryFilesOfDeadProcessesAreRemoved) {
  Folder dir("temps");
  // A live process (this test) and a dead one (a child that has exited).
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);
  const std::string live_tmp = dir / ("c.h5.tmp-" + std::to_string(getpid())), dead_tmp = dir / ("c.h5.tmp-" + std::to_string(dead));
  std::ofstream(live_tmp) << "live";
  std::ofstream(dead_tmp) << "dead";
  ASSERT_EQ(run({"campaign", "smoke", "--out", "c.h5", "--quiet"}, dir.path()).code, 0);
  EXPECT_TRUE(fs::exists(live_tmp));
  EXPECT_FALSE(fs::exists(dead_tmp));
  // A refused run removes nothing at all.
  std::ofstream(dead_tmp) << "dead";
  EXPECT_EQ(run({"campaign", "smoke", "--out", "c.h5", "--quiet"}, dir.path()).code, 2);
  EXPECT_TRUE(fs::exists(dead_tmp));
}

TEST(Reliability, RandomDamageToAKilledJournalLosesNoIntactRun) {
  ftcmc::Rng rng(2026, 0, "journal-damage");
  for (int trial = 0; trial < 4; ++trial) {
    Folder dir("damage");
    const pid_t pid = ftcmc::test::start(campaign_args("K.h5"), dir.path());
    ASSERT_TRUE(ftcmc::test::wait_for_size(dir / "K.h5.journal", 150000));
    kill(pid, SIGKILL);
    ftcmc::test::wait_for(pid);
    // Flip a bit at 1 + trial random offsets past the header.
    const std::string j = dir / "K.h5.journal";
    const auto size = fs::file_size(j);
    std::fstream f(j, std::ios::in | std::ios::out | std::ios::binary);
    for (int i = 0; i <= trial; ++i) {
      const auto off = static_cast<std::streamoff>(200 + rng.next() % (size - 200));
      f.seekg(off);
      char c = 0;
      f.get(c);
      f.seekp(off);
      f.put(static_cast<char>(c ^ (1 << (rng.next() % 8))));
    }
    f.close();
    const auto r = run(campaign_args("K.h5", {"--resume", "--threads", "1"}), dir.path());
    ASSERT_EQ(r.code, 0) << r.text;
    expect_same_runs(clean_reference(), dir / "K.h5");
  }
}

TEST(Reliability, SignalsDuringTheAssemblyStillWriteThePartialFile) {
  Folder dir("signals");
  const std::vector<std::string> args = {"campaign", "paper_robustness", "--runs", "300", "--set", "output.histories=all", "--set",
                                         "campaign.variants=ndi,ndi_rbf_ndo,indi,indi_ndo", "--quiet", "--out", "S.h5"};
  const pid_t pid = ftcmc::test::start(args, dir.path());
  ASSERT_TRUE(ftcmc::test::wait_for_size(dir / "S.h5.journal", 40 << 20));
  kill(pid, SIGINT);
  for (int sig : {SIGINT, SIGTERM, SIGINT, SIGTERM}) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    kill(pid, sig);
  }
  EXPECT_EQ(ftcmc::test::wait_for(pid), 130);
  ASSERT_TRUE(fs::exists(dir / "S.h5"));
  EXPECT_EQ(ftcmc::io::h5_read_string_attribute(dir / "S.h5", "/", "complete"), "0");
  const auto rows = ftcmc::io::h5_read_int_dataset(dir / "S.h5", "/runs/run").size();
  EXPECT_GT(rows, 0u);
  for (const auto& n : dir.names()) EXPECT_EQ(n.find(".tmp-"), std::string::npos) << n;
  // The journal holds at least what the partial file does, and the resume completes it.
  std::vector<std::string> resume = args;
  resume.push_back("--resume");
  ASSERT_EQ(run(resume, dir.path()).code, 0);
  EXPECT_EQ(ftcmc::io::h5_read_string_attribute(dir / "S.h5", "/", "complete"), "1");
  EXPECT_EQ(ftcmc::io::h5_read_int_dataset(dir / "S.h5", "/runs/run").size(), 1200u);
}

TEST(Reliability, ResumeChecksTheCampaignAndResumesAPartialFileWithoutItsJournal) {
  Folder dir("resume");
  const pid_t pid = ftcmc::test::start(campaign_args("P.h5"), dir.path());
  ASSERT_TRUE(ftcmc::test::wait_for_size(dir / "P.h5.journal", 150000));
  kill(pid, SIGINT);
  ASSERT_EQ(ftcmc::test::wait_for(pid), 130);
  ASSERT_EQ(ftcmc::io::h5_read_string_attribute(dir / "P.h5", "/", "complete"), "0");
  fs::remove(dir / "P.h5.journal");
  // Another campaign, another --runs or --seed: refused, the file untouched.
  const auto size = fs::file_size(dir / "P.h5");
  for (const auto& extra : {std::vector<std::string>{"--seed", "5"}, std::vector<std::string>{"--set", "failure.bank_deg=50"}}) {
    const auto r = run(campaign_args("P.h5", {"--resume", extra[0], extra[1]}), dir.path());
    EXPECT_EQ(r.code, 2) << r.text;
    EXPECT_NE(r.text.find("belongs to another campaign"), std::string::npos) << r.text;
  }
  const auto other = run({"campaign", "smoke", "--out", "P.h5", "--resume"}, dir.path());
  EXPECT_EQ(other.code, 2) << other.text;
  EXPECT_EQ(fs::file_size(dir / "P.h5"), size);
  // The partial file itself resumes, to the clean result.
  const auto r = run(campaign_args("P.h5", {"--resume"}), dir.path());
  ASSERT_EQ(r.code, 0) << r.text;
  expect_same_runs(clean_reference(), dir / "P.h5");
  const auto again = run(campaign_args("P.h5", {"--resume"}), dir.path());
  EXPECT_EQ(again.code, 0);
  // An empty journal (disk full at start, or a kill before its header) blocks nothing.
  std::ofstream(dir / "E.h5.journal").close();
  EXPECT_EQ(run({"campaign", "smoke", "--out", "E.h5", "--quiet"}, dir.path()).code, 0);
  std::ofstream(dir / "F.h5.journal").close();
  EXPECT_EQ(run({"campaign", "smoke", "--out", "F.h5", "--quiet", "--resume"}, dir.path()).code, 0);
}

namespace {
// A tmpfs of the given size at a fresh folder (root only), unmounted at the end.
class SmallDisk {
 public:
  explicit SmallDisk(const std::string& path, const std::string& size) : path_(path) {
    fs::create_directories(path);
    ok_ = ::mount("tmpfs", path.c_str(), "tmpfs", 0, ("size=" + size).c_str()) == 0;
  }
  ~SmallDisk() {
    if (ok_) ::umount2(path_.c_str(), MNT_DETACH);
  }
  bool ok() const { return ok_; }
  void resize(const std::string& size) { ::mount("tmpfs", path_.c_str(), "tmpfs", MS_REMOUNT, ("size=" + size).c_str()); }

 private:
  std::string path_;
  bool ok_ = false;
};
}  // namespace

TEST(Reliability, AFullDiskIsAnErrorWithEveryCompletedRunKept) {
  Folder dir("diskfull");
  SmallDisk disk(dir / "small", "300k");
  if (!disk.ok()) GTEST_SKIP() << "mounting a tmpfs needs root (CI runs as root): the disk-full family is not tested here";
  // Under LeakSanitizer, for the commands this test runs only: HDF5 1.10.8 (Debian 12) leaks its
  // metadata accumulator when the flush of a closing file fails, as here by design
  // (https://github.com/HDFGroup/hdf5/issues/4585, fixed in 1.14.5). Its frames have no frame
  // pointers, so the library is named, not the function.
  {
    std::ofstream supp(dir / "lsan.supp");
    supp << "leak:libhdf5\n";
  }
  ::setenv("LSAN_OPTIONS", ("suppressions=" + (dir / "lsan.supp")).c_str(), 1);
  const std::string small = dir / "small";
  // simulate: no crash, no temporary file left.
  auto r = run({"simulate", "paper", "--out", "P.h5"}, small);
  EXPECT_EQ(r.code, 4) << r.text;
  EXPECT_NE(r.text.find("cannot write"), std::string::npos) << r.text;
  for (const auto& e : fs::directory_iterator(small)) ADD_FAILURE() << "left " << e.path();
  // campaign: the journal fills the disk; the runs written before are kept and resume completes.
  const std::vector<std::string> c = {"campaign", "smoke", "--set", "output.histories=all", "--quiet", "--out", "C.h5"};
  r = run(c, small);
  EXPECT_EQ(r.code, 4) << r.text;
  EXPECT_NE(r.text.find("No space left on device"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("--resume"), std::string::npos) << r.text;
  EXPECT_TRUE(fs::exists(small + "/C.h5.journal"));
  EXPECT_FALSE(fs::exists(small + "/C.h5"));
  std::vector<std::string> resume = c;
  resume.push_back("--resume");
  r = run(resume, small);  // in place, still full
  EXPECT_EQ(r.code, 4) << r.text;
  // The journal fits, the HDF5 file does not: still a clean error, the journal whole.
  disk.resize("2500k");
  r = run(resume, small);
  EXPECT_EQ(r.code, 4) << r.text;
  EXPECT_NE(r.text.find("cannot write"), std::string::npos) << r.text;
  for (const auto& e : fs::directory_iterator(small)) EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos) << e.path();
  disk.resize("40m");
  r = run(resume, small);
  ASSERT_EQ(r.code, 0) << r.text;
  const std::string ref = dir / "ref.h5";
  ASSERT_EQ(run({"campaign", "smoke", "--set", "output.histories=all", "--quiet", "--out", ref}).code, 0);
  expect_same_runs(ref, small + "/C.h5");
  // An edit in place (sensitivity) and a merge on a disk with no room for their copy: the error says
  // why and names the file, and C.h5 is as it was.
  const auto kb = static_cast<long>(fs::file_size(small + "/C.h5") / 1024);
  disk.resize(std::to_string(kb + 64) + "k");
  auto bytes = [](const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  const std::string before = bytes(small + "/C.h5");
  r = run({"sensitivity", "C.h5"}, small);
  EXPECT_EQ(r.code, 4) << r.text;
  EXPECT_NE(r.text.find("C.h5"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("No space left on device"), std::string::npos) << r.text;
  EXPECT_EQ(r.text.find("Success"), std::string::npos) << r.text;
  r = run({"merge", "--out", "M.h5", "C.h5", "--quiet"}, small);
  EXPECT_EQ(r.code, 4) << r.text;
  EXPECT_NE(r.text.find("cannot write M.h5"), std::string::npos) << r.text;
  EXPECT_TRUE(bytes(small + "/C.h5") == before);
  for (const auto& e : fs::directory_iterator(small)) EXPECT_EQ(e.path().filename().string(), "C.h5") << e.path();
}
