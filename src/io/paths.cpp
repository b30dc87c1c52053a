#include "io/paths.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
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

namespace {
std::string& data_dir_default() {
  static std::string d;
  return d;
}
}  // namespace

void set_data_dir(const std::string& dir) { data_dir_default() = dir; }

std::string data_dir() {
  if (const char* env = std::getenv("FTCMC_DATA_DIR"); env && *env) return env;
  if (!data_dir_default().empty()) return data_dir_default();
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

bool is_companion_name(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  auto ends = [&](const std::string& s) { return name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0; };
  if (ends(".journal") || ends(".lock")) return true;
  const auto t = name.rfind(".tmp-");
  return t != std::string::npos && t > 0 && t + 5 < name.size() &&
         name.find_first_not_of("0123456789", t + 5) == std::string::npos;
}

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
      // A lock file left by a process that a signal ended is harmless (the kernel released the
      // lock), but it is removed all the same.
      cleanup_ = std::make_unique<CleanupOnSignal>(path);
      return;
    }
    ::close(fd_);
    fd_ = -1;
  }
  throw InputError(show(path), 0, option, "cannot take the lock: the lock file keeps changing");
}

FileLock::~FileLock() {
  cleanup_.reset();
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

std::string lock_path(const std::string& out) { return out + ".lock"; }

namespace {
void check_output_name(const std::string& path, const std::string& option) {
  if (is_companion_name(path))
    throw InputError(show(path), 0, option,
                     "is named like the journal, lock or temporary file of another output (*.journal, *.lock, *.tmp-PID); "
                     "ftcmc keeps those beside each output, so give another name");
}
}  // namespace

OutputClaim::OutputClaim(const std::string& path, const std::vector<std::string>& inputs, const std::string& option, bool replace)
    : path_(path), lock_((check_output_name(path, option), check_output_path(path, inputs, option),
                          check_output_path(lock_path(path), inputs, option), lock_path(path)),
                         path, option) {
  // Only now, with the lock held, can an existence check not be overtaken by another writer.
  std::error_code ec;
  if (!replace && fs::exists(fs::symlink_status(path, ec))) throw InputError(show(path), 0, option, "output exists; pass --force to overwrite");
  remove_stale_temporaries(path);
}

std::string edit_target(const std::string& path, const std::string& option) {
  std::error_code ec;
  const fs::path target = fs::canonical(path, ec);
  if (ec) throw InputError(show(path), 0, option, "cannot be opened: " + ec.message());
  struct stat st {};
  if (::stat(target.c_str(), &st) != 0) throw InputError(show(path), 0, option, std::string("cannot be opened: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw InputError(show(path), 0, option, "is not a regular file");
  if (st.st_nlink > 1)
    throw InputError(show(path), 0, option,
                     "has " + std::to_string(st.st_nlink) +
                         " hard links: an edit (a copy renamed over the file) would split them; run on a copy, or with --no-write");
  if (::access(target.parent_path().c_str(), W_OK) != 0)
    throw InputError(show(path), 0, option, "its folder " + show(target.parent_path().string()) + " is not writable");
  return target.string();
}

// ---- cleanup on signals -------------------------------------------------------------------------

namespace {
constexpr int kCleanupSlots = 64;
struct CleanupSlot {
  std::atomic<int> state{0};  // 0 free, 1 being filled, 2 armed
  bool folder = false;
  bool tree = false;
  std::uint64_t order = 0;
  char path[4096] = {};
};
CleanupSlot g_cleanup[kCleanupSlots];
std::atomic<std::uint64_t> g_cleanup_order{0};

// The directory entries getdents64 returns (getdents64(2)).
struct LinuxDirent64 {
  std::uint64_t d_ino;
  std::int64_t d_off;
  unsigned short d_reclen;
  unsigned char d_type;
  char d_name[1];
};

// Removes name (in dirfd) and all it holds, async-signal-safely: openat, getdents64, unlinkat,
// lseek and close only, no allocation; links are removed, never followed.
void remove_tree_at(int dirfd, const char* name, int depth) {
  if (::unlinkat(dirfd, name, 0) == 0 || errno != EISDIR || depth > 64) return;
  const int fd = ::openat(dirfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return;
  alignas(8) char buf[4096];
  for (int pass = 0; pass < 64; ++pass) {  // entries removed while reading may be skipped: read again
    bool any = false;
    ::lseek(fd, 0, SEEK_SET);
    for (;;) {
      const long n = ::syscall(SYS_getdents64, fd, buf, sizeof buf);
      if (n <= 0) break;
      for (long off = 0; off < n;) {
        const auto* d = reinterpret_cast<const LinuxDirent64*>(buf + off);
        off += d->d_reclen;
        if (std::strcmp(d->d_name, ".") == 0 || std::strcmp(d->d_name, "..") == 0) continue;
        any = true;
        remove_tree_at(fd, d->d_name, depth + 1);
      }
    }
    if (!any) break;
  }
  ::close(fd);
  ::unlinkat(dirfd, name, AT_REMOVEDIR);
}

// Async-signal-safe: unlink, rmdir, the tree removal above and raise only.
void cleanup_and_die(int sig) {
  for (auto& s : g_cleanup)
    if (s.state.load() == 2 && s.tree) remove_tree_at(AT_FDCWD, s.path, 0);
  for (auto& s : g_cleanup)
    if (s.state.load() == 2 && !s.folder && !s.tree) ::unlink(s.path);
  for (;;) {  // folders latest first: a folder made inside another is removed before it
    CleanupSlot* last = nullptr;
    for (auto& s : g_cleanup)
      if (s.state.load() == 2 && s.folder && (!last || s.order > last->order)) last = &s;
    if (!last) break;
    ::rmdir(last->path);
    last->state.store(3);  // done: never looked at again in this process, which is ending
  }
  ::raise(sig);  // SA_RESETHAND: the default action, now that the files are gone
}
}  // namespace

void install_cleanup_on_signals() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) != 0 || old.sa_handler == SIG_IGN) continue;  // nohup: stays ignored
    struct sigaction sa {};
    sa.sa_handler = cleanup_and_die;
    sa.sa_flags = SA_RESETHAND;
    sigemptyset(&sa.sa_mask);
    ::sigaction(sig, &sa, nullptr);
  }
}

CleanupOnSignal::CleanupOnSignal(const std::string& path, Kind kind) {
  if (path.size() >= sizeof(CleanupSlot::path)) return;  // no such path on Linux (PATH_MAX)
  for (int i = 0; i < kCleanupSlots; ++i) {
    int free = 0;
    if (!g_cleanup[i].state.compare_exchange_strong(free, 1)) continue;
    CleanupSlot& s = g_cleanup[i];
    std::memcpy(s.path, path.c_str(), path.size() + 1);
    s.folder = kind == Kind::Folder;
    s.tree = kind == Kind::Tree;
    s.order = ++g_cleanup_order;
    s.state.store(2);
    slot_ = i;
    return;
  }
}

CleanupOnSignal::~CleanupOnSignal() {
  if (slot_ >= 0) g_cleanup[slot_].state.store(0);
}

std::string make_private_temp_folder(const std::string& prefix) {
  remove_dead_process_folders(prefix);
  std::string templ = (fs::temp_directory_path() / (prefix + std::to_string(::getpid()) + "-XXXXXX")).string();
  if (!::mkdtemp(templ.data())) throw IoError("cannot create a folder " + templ + ": " + std::strerror(errno));
  return templ;
}

void remove_dead_process_folders(const std::string& prefix) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const auto pid = parse_integer(name.substr(prefix.size(), name.find('-', prefix.size()) - prefix.size()));
    if (pid && *pid > 0 && *pid <= std::numeric_limits<pid_t>::max() && ::kill(static_cast<pid_t>(*pid), 0) != 0 && errno == ESRCH)
      fs::remove_all(e.path(), ec);
  }
}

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
