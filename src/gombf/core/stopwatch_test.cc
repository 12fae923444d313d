#include "gombf/core/stopwatch.h"

#include <gtest/gtest.h>

#include <thread>

namespace gombf {
namespace {

// Burns about `seconds` of this thread's CPU.
void Spin(double seconds) {
  const double end = ThreadCpuSeconds() + seconds;
  volatile double sink = 0;
  while (ThreadCpuSeconds() < end) sink = sink + 1;
}

TEST(Stopwatch, MeasuresWallAndCpuTimeAndLaps) {
  Stopwatch thread_clock(CpuClock::kThread);
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  const TimeSpan asleep = thread_clock.Lap();
  EXPECT_GE(asleep.wall_seconds, 0.029);  // sleeping takes wall time ...
  EXPECT_LT(asleep.cpu_seconds, 0.02);    // ... and next to no CPU
  Spin(0.03);
  const TimeSpan busy = thread_clock.Lap();  // the lap restarted the clock: only the spin counts
  EXPECT_GE(busy.cpu_seconds, 0.03);
  EXPECT_GE(busy.wall_seconds, busy.cpu_seconds * 0.99);
  EXPECT_LT(busy.wall_seconds, asleep.wall_seconds + busy.cpu_seconds + 1.0);
  EXPECT_NEAR(thread_clock.WallMilliseconds(), 1e3 * thread_clock.WallSeconds(), 1.0);
  Stopwatch process_clock;
  Spin(0.01);
  EXPECT_GE(process_clock.CpuSeconds(), 0.01);
}

}  // namespace
}  // namespace gombf
