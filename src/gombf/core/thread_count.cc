#include "gombf/core/thread_count.h"

#include <omp.h>

#include <algorithm>

namespace gombf {

int ResolveThreadCount(int requested) { return requested > 0 ? requested : std::max(1, omp_get_max_threads()); }

}  // namespace gombf
