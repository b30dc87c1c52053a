#pragma once
// The first exception thrown on a worker of an OpenMP region, kept and rethrown on the calling thread
// after the region: an exception must not leave a region's structured block (OpenMP 5.1 §2.1), and
// one that does ends the whole process (std::terminate), the campaign's other workers with it.
#include <atomic>
#include <exception>
#include <mutex>

namespace ftcmc::campaign {

class ParallelError {
 public:
  /// Runs f on this worker, keeping what it throws (the first throw of all the workers is kept).
  template <class F>
  void guard(F&& f) noexcept {
    try {
      f();
    } catch (...) {
      keep();
    }
  }
  /// Whether a worker threw: the others stop taking work.
  bool any() const { return any_.load(std::memory_order_relaxed); }
  /// Rethrows the kept exception, if any (on the thread that opened the region, after it).
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void keep() noexcept {
    const std::lock_guard<std::mutex> l(m_);
    if (!error_) error_ = std::current_exception();
    any_.store(true);
  }
  std::mutex m_;
  std::exception_ptr error_;
  std::atomic<bool> any_{false};
};

}  // namespace ftcmc::campaign
