#pragma once
// The progress of a long command on stderr: a bar redrawn every 200 ms on a terminal, a line every
// 10 s otherwise (a batch job's log), nothing if quiet. Campaigns and searches share it.
#include <string>

namespace ftcmc::campaign {

class Progress {
 public:
  /// `total` simulations, of which `already` were done before (a resume); `eta`: show the time left
  /// (a search's total is a bound it may not reach, so it shows none).
  Progress(const char* tool, bool quiet, long total, long already = 0, bool eta = true);
  /// `done`: the simulations finished in this process; `what`: the state ("3 failed", "best margin 0.12").
  void update(long done, const std::string& what);
  /// A new total; `estimate`: an expected count (shown as ~N, its time left as ~), not a known one.
  void set_total(long total, bool estimate) {
    total_ = total;
    estimate_ = estimate;
  }
  /// Ends a terminal's bar with a new line.
  void finish();

 private:
  const char* tool_;
  bool quiet_, tty_, eta_, estimate_ = false;
  long total_, already_;
  double t0_ = 0, last_ = -1e9;
};

}  // namespace ftcmc::campaign
