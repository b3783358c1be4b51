#pragma once
// Wall-clock budgets: every query takes one and returns within it.
#include <chrono>
#include <limits>

namespace pickplan {

class Deadline {
 public:
  using Clock = std::chrono::steady_clock;

  /// A deadline `seconds` from now; a non-positive or infinite budget means "no limit".
  /// No limit.
  Deadline() : start_(Clock::now()) {}
  explicit Deadline(double seconds) : start_(Clock::now()) {
    if (seconds > 0 && seconds < 1e9) {
      end_ = start_ +
             std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
      limited_ = true;
    }
  }
  /// A deadline `seconds` after `start` (a time already past, e.g. when the process began).
  Deadline(Clock::time_point start, double seconds) : Deadline(seconds) {
    const auto shift = start_ - start;
    start_ = start;
    if (limited_) end_ -= shift;
  }
  static Deadline unlimited() { return Deadline(); }

  bool expired() const { return limited_ && Clock::now() >= end_; }
  bool limited() const { return limited_; }
  double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  double remaining_s() const {
    if (!limited_) return std::numeric_limits<double>::infinity();
    return std::chrono::duration<double>(end_ - Clock::now()).count();
  }

 private:
  Clock::time_point start_;
  Clock::time_point end_{};
  bool limited_ = false;
};

/// Simple stopwatch for the timings written into every Result.
class Stopwatch {
 public:
  Stopwatch() : t0_(Deadline::Clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(Deadline::Clock::now() - t0_).count();
  }

 private:
  Deadline::Clock::time_point t0_;
};

}  // namespace pickplan
