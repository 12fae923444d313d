// CPU time clocks for measurements: on a machine shared with other work, CPU time is what code costs;
// wall time also counts waiting for a core.
#pragma once

#include <time.h>

namespace gombf {

// CPU seconds used by the calling thread (CLOCK_THREAD_CPUTIME_ID).
inline double ThreadCpuSeconds() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

// CPU seconds used by all threads of this process (CLOCK_PROCESS_CPUTIME_ID).
inline double ProcessCpuSeconds() {
  timespec now{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

}  // namespace gombf
