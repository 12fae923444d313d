// One timer for every measurement: wall seconds (steady_clock) and, beside them, the CPU seconds of the
// whole process or of the calling thread (cpu_time.h), since the start or the last lap. On a shared
// machine the CPU time is what code costs; the wall time also counts waiting for a core.
#pragma once

#include <chrono>

#include "gombf/core/cpu_time.h"

namespace gombf {

enum class CpuClock { kProcess, kThread };

struct TimeSpan {
  double wall_seconds = 0;
  double cpu_seconds = 0;
};

class Stopwatch {
 public:
  // Starts now.
  explicit Stopwatch(CpuClock cpu_clock = CpuClock::kProcess) : cpu_clock_(cpu_clock) { Restart(); }

  void Restart() {
    wall_start_ = Clock::now();
    cpu_start_ = CpuNow();
  }
  double WallSeconds() const { return std::chrono::duration<double>(Clock::now() - wall_start_).count(); }
  double WallMilliseconds() const { return 1e3 * WallSeconds(); }
  double CpuSeconds() const { return CpuNow() - cpu_start_; }
  TimeSpan Elapsed() const { return {WallSeconds(), CpuSeconds()}; }
  // The time since the start or the previous lap; the next lap starts now.
  TimeSpan Lap() {
    const TimeSpan span = Elapsed();
    Restart();
    return span;
  }

 private:
  using Clock = std::chrono::steady_clock;
  double CpuNow() const { return cpu_clock_ == CpuClock::kThread ? ThreadCpuSeconds() : ProcessCpuSeconds(); }

  CpuClock cpu_clock_;
  Clock::time_point wall_start_;
  double cpu_start_ = 0;
};

}  // namespace gombf
