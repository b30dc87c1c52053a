#include "run/progress.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace ftcmc::campaign {

namespace {
double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::string clock_text(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  char b[32];
  const long t = static_cast<long>(s + 0.5);
  std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return b;
}
}  // namespace

Progress::Progress(const char* tool, bool quiet, long total, long already, bool eta)
    : tool_(tool), quiet_(quiet), tty_(::isatty(2) != 0), eta_(eta), total_(total), already_(already), t0_(now_s()), last_(tty_ ? -1e9 : t0_) {}

void Progress::update(long done, const std::string& what) {
  if (quiet_) return;
  const double t = now_s();
  if (t - last_ < (tty_ ? 0.2 : 10.0)) return;
  last_ = t;
  const double rate = done / std::max(t - t0_, 1e-9);
  const long n = already_ + done;
  const char* about = estimate_ ? "~" : "";
  const std::string eta = eta_ ? ", ETA " + std::string(about) + clock_text(std::max(0L, total_ - n) / std::max(rate, 1e-9)) : "";
  if (tty_) {
    const int width = 30, fill = static_cast<int>(width * std::min(1.0, static_cast<double>(n) / static_cast<double>(std::max(total_, 1L))));
    std::fprintf(stderr, "\r[%.*s%*s] %ld/%s%ld sims, %s, %.1f sims/s%s   ", fill, "##############################", width - fill, "", n,
                 about, total_, what.c_str(), rate, eta.c_str());
  } else {
    std::fprintf(stderr, "ftcmc %s: %ld/%s%ld sims, %s, %.1f sims/s%s\n", tool_, n, about, total_, what.c_str(), rate, eta.c_str());
  }
  std::fflush(stderr);
}

void Progress::finish() {
  if (!quiet_ && tty_ && last_ > -1e9) std::fprintf(stderr, "\n");
}

}  // namespace ftcmc::campaign
