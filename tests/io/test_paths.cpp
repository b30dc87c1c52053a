// Outputs claimed before any work, edits in place of the file the user named, and temporary files
// that a signal does not leave behind.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "io/paths.h"
#include "util/error.h"

using namespace ftcmc;
namespace fs = std::filesystem;

namespace {

struct Folder {
  fs::path path;
  Folder() : path(fs::temp_directory_path() / ("ftcmc-paths-" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Folder() { fs::remove_all(path); }
  std::string operator/(const std::string& n) const { return (path / n).string(); }
};

void touch(const std::string& p, const std::string& text = "x") { std::ofstream(p) << text; }

}  // namespace

TEST(Paths, CompanionNamesAreTheJournalLockAndTemporaryFiles) {
  for (const char* n : {"a.h5.journal", "dir/a.h5.lock", "a.h5.tmp-123", ".journal2.lock"}) EXPECT_TRUE(io::is_companion_name(n)) << n;
  for (const char* n : {"a.h5", "journal", ".journal", "a.tmp-", "a.tmp-12x", "lock.h5", "a.journal.h5"})
    EXPECT_FALSE(io::is_companion_name(n)) << n;
}

TEST(Paths, AClaimTakesTheLockBeforeItLooksForAnOldOutput) {
  Folder d;
  const std::string out = d / "o.h5";
  {
    const io::OutputClaim claim(out, {}, "--out", false);
    // A second writer, whatever it is and even with --force, is refused while the first holds it.
    EXPECT_THROW(io::OutputClaim(out, {}, "--out", true), InputError);
    EXPECT_TRUE(fs::exists(out + ".lock"));
  }
  EXPECT_FALSE(fs::exists(out + ".lock"));
  touch(out);
  EXPECT_THROW(io::OutputClaim(out, {}, "--out", false), InputError);
  EXPECT_NO_THROW(io::OutputClaim(out, {}, "--out", true));
  EXPECT_THROW(io::OutputClaim(d / "o.h5.journal", {}, "--out", true), InputError);
  EXPECT_THROW(io::OutputClaim(out, {out}, "--out", true), InputError);  // an input
}

TEST(Paths, AnEditFollowsALinkAndRefusesHardLinks) {
  Folder d;
  const std::string real = d / "real.h5", sym = d / "sym.h5", hard = d / "hard.h5";
  touch(real);
  fs::create_symlink(real, sym);
  EXPECT_EQ(io::edit_target(sym, "file"), fs::canonical(real).string());
  fs::create_hard_link(real, hard);
  try {
    (void)io::edit_target(real, "file");
    ADD_FAILURE() << "a file with two hard links accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("2 hard links"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)io::edit_target(d / "missing.h5", "file"), InputError);
}

TEST(Paths, ASignalRemovesTheRegisteredFilesAndEndsTheProcessAsItWould) {
  Folder d;
  const std::string tmp = d / "out.h5.tmp-1", keep = d / "other";
  const std::string dir = d / "stored";
  touch(keep);
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
    touch(tmp);
    fs::create_directories(dir);
    touch(dir + "/a.ini");
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      io::install_cleanup_on_signals();
      io::CleanupOnSignal f(tmp), folder(dir, io::CleanupOnSignal::Kind::Folder), inner(dir + "/a.ini");
      ::raise(sig);
      ::_exit(0);  // not reached: the signal ends the process
    }
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << sig;
    EXPECT_FALSE(fs::exists(tmp)) << sig;
    EXPECT_FALSE(fs::exists(dir)) << sig;
    EXPECT_TRUE(fs::exists(keep));
  }
  // Unregistered (committed or removed by its owner) is never touched.
  touch(tmp);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    io::install_cleanup_on_signals();
    { io::CleanupOnSignal f(tmp); }
    ::raise(SIGTERM);
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(fs::exists(tmp));
}
