#pragma once
// Child processes for the CLI tests: the ftcmc binary run with an argument vector (no shell), in a
// folder of its own, its output captured; or started in the background to be signalled.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace ftcmc::test {

struct Result {
  int code;          ///< exit code, or 128 + signal
  std::string text;  ///< stdout and stderr
};

inline int exit_code(int st) { return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st); }

/// Starts FTCMC_CLI with args in cwd; output to `log` (or /dev/null).
inline pid_t start(const std::vector<std::string>& args, const std::string& cwd = "", const std::string& log = "/dev/null") {
  std::vector<std::string> words{FTCMC_CLI};
  words.insert(words.end(), args.begin(), args.end());
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (auto& w : words) argv.push_back(w.data());
    argv.push_back(nullptr);
    if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(126);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

inline int wait_for(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return exit_code(st);
}

inline Result run(const std::vector<std::string>& args, const std::string& cwd = "") {
  const std::string log = std::filesystem::temp_directory_path() / ("ftcmc-test-" + std::to_string(getpid()) + ".log");
  const int code = wait_for(start(args, cwd, log));
  std::string text;
  if (FILE* f = std::fopen(log.c_str(), "r")) {
    char buf[4096];
    while (std::size_t n = std::fread(buf, 1, sizeof buf, f)) text.append(buf, n);
    std::fclose(f);
  }
  std::filesystem::remove(log);
  return {code, text};
}

/// Waits until `path` exists and holds more than `bytes` (or the timeout passes).
inline bool wait_for_size(const std::string& path, std::uintmax_t bytes, double timeout_s = 60) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    std::error_code ec;
    if (std::filesystem::exists(path, ec) && std::filesystem::file_size(path, ec) > bytes) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

/// A fresh folder, removed with everything in it at the end of the test.
class Folder {
 public:
  explicit Folder(const std::string& name) {
    path_ = std::filesystem::path(::testing::TempDir()) / ("ftcmc-" + name + "-" + std::to_string(getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~Folder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string path() const { return path_.string(); }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  /// The names in the folder.
  std::set<std::string> names() const {
    std::set<std::string> s;
    for (const auto& e : std::filesystem::directory_iterator(path_)) s.insert(e.path().filename().string());
    return s;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace ftcmc::test
