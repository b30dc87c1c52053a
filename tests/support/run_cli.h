#pragma once
// Runs the ftcmc binary under test with a shell command line; returns its exit code and output.
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace ftcmc::test {

struct CliOut {
  int code;
  std::string text;  ///< stdout and stderr
};

inline CliOut run_ftcmc(const std::string& args) {
  const std::string cmd = std::string(FTCMC_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

}  // namespace ftcmc::test
