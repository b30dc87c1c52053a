#include "io/paths.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>

#include "io/ini.h"
#include "util/error.h"
#include "util/utc_time.h"

namespace ftcmc::io {

namespace fs = std::filesystem;

std::string data_dir() {
  if (const char* env = std::getenv("FTCMC_DATA_DIR"); env && *env) return env;
  // The executable does not move while it runs: read its link once (a campaign asks for every run).
  static const std::string beside_exe = [] {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) return std::string("share/ftcmc");
    return (exe.parent_path().parent_path() / "share" / "ftcmc").lexically_normal().string();
  }();
  return beside_exe;
}

std::string resolve_data_file(const std::string& name_or_path, const std::string& subdir,
                              const std::string& ext, const std::string& what) {
  std::error_code ec;
  const std::string shown = escaped_excerpt(name_or_path, 200);
  if (fs::is_regular_file(name_or_path, ec)) return name_or_path;
  if (fs::exists(name_or_path, ec)) throw InputError(shown, 0, "", what + " is not a regular file");
  const bool has_ext = name_or_path.size() > ext.size() && name_or_path.compare(name_or_path.size() - ext.size(), ext.size(), ext) == 0;
  const bool is_name = name_or_path.find('/') == std::string::npos && !has_ext;
  const fs::path shipped = fs::path(data_dir()) / subdir / (name_or_path + ext);
  if (is_name && fs::is_regular_file(shipped, ec)) return shipped.string();
  if (!is_name) throw InputError(shown, 0, "", "no such " + what + " file");
  throw InputError("", 0, "", "no " + what + " '" + shown + "': not a file, and not a shipped name (looked for " +
                                  escaped_excerpt(shipped.string(), 200) + ")");
}

std::string parent_dir(const std::string& path) { return fs::path(path).parent_path().string(); }

}  // namespace ftcmc::io

namespace ftcmc::io {

namespace {
std::string show(const std::string& p) { return escaped_excerpt(p, 200); }
}  // namespace

void check_output_path(const std::string& path, const std::vector<std::string>& inputs, const std::string& option) {
  std::error_code ec;
  if (path.empty()) throw InputError("", 0, option, "empty path");
  const fs::path p(path);
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  if (!fs::is_directory(dir, ec)) throw InputError(show(path), 0, option, "folder does not exist");
  if (::access(dir.c_str(), W_OK) != 0) throw InputError(show(path), 0, option, "folder is not writable");
  const fs::file_status st = fs::symlink_status(p, ec);
  if (fs::exists(st)) {
    if (fs::is_symlink(st)) throw InputError(show(path), 0, option, "is a symbolic link; give the file it points to");
    if (!fs::is_regular_file(st)) throw InputError(show(path), 0, option, "exists and is not a regular file (a folder or device); refusing to replace it");
    for (const auto& in : inputs)
      if (!in.empty() && fs::equivalent(p, in, ec))
        throw InputError(show(path), 0, option, "is an input of this command (" + show(in) + "); refusing to overwrite it");
  }
}

FileLock::FileLock(const std::string& path, const std::string& guarded, const std::string& option) : path_(path) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw InputError(show(path), 0, option, std::string("cannot create the lock file: ") + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      char who[256] = {};
      const ssize_t n = ::pread(fd_, who, sizeof who - 1, 0);
      ::close(fd_);
      fd_ = -1;
      std::string holder = n > 0 ? trim(std::string(who, static_cast<std::size_t>(n))) : "another process";
      throw InputError(show(guarded), 0, option,
                       "is being written by another ftcmc (" + escaped_excerpt(holder, 120) + "); wait for it or stop it");
    }
    // The holder before us may have removed the file between our open and our lock: then we hold a
    // lock on a name that no longer exists, and must take the new file's.
    struct stat a {}, b {};
    if (::fstat(fd_, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino) {
      char host[128] = {};
      ::gethostname(host, sizeof host - 1);
      const std::string who = "pid " + std::to_string(::getpid()) + " on " + host + ", since " + utc_now() + "\n";
      if (::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, who.data(), who.size(), 0) < 0) {
        // The lock holds without the note; nothing to do.
      }
      return;
    }
    ::close(fd_);
    fd_ = -1;
  }
  throw InputError(show(path), 0, option, "cannot take the lock: the lock file keeps changing");
}

FileLock::~FileLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());  // while still held: nobody can lock this file after it is gone
  ::close(fd_);
}

std::string free_space_note(const std::string& path) {
  struct statvfs st {};
  const fs::path dir = fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
  if (::statvfs(dir.c_str(), &st) != 0) return "";
  const double free_b = static_cast<double>(st.f_bavail) * static_cast<double>(st.f_frsize);
  if (free_b > 64.0 * (1 << 20)) return "";
  char b[96];
  std::snprintf(b, sizeof b, "; %.0f kB free on that disk now", free_b / 1e3);
  return b;
}

std::string temporary_path(const std::string& path) { return path + ".tmp-" + std::to_string(::getpid()); }

void remove_stale_temporaries(const std::string& path) {
  const fs::path p(path);
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  const std::string stem = p.filename().string() + ".tmp-";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(stem, 0) != 0) continue;
    const auto pid = parse_integer(name.substr(stem.size()));
    if (!pid || *pid <= 0 || *pid > std::numeric_limits<pid_t>::max()) continue;
    if (::kill(static_cast<pid_t>(*pid), 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
    fs::remove(e.path(), ec);
  }
}

}  // namespace ftcmc::io
