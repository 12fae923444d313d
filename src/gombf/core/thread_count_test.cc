#include "gombf/core/thread_count.h"

#include <gtest/gtest.h>
#include <omp.h>

namespace gombf {
namespace {

TEST(ResolveThreadCount, PositiveCountsPassAndZeroMeansOpenMpsTeam) {
  EXPECT_EQ(ResolveThreadCount(1), 1);
  EXPECT_EQ(ResolveThreadCount(7), 7);
  const int all = omp_get_max_threads();
  EXPECT_EQ(ResolveThreadCount(0), std::max(1, all));
  EXPECT_EQ(ResolveThreadCount(-3), std::max(1, all));
  omp_set_num_threads(3);  // what OMP_NUM_THREADS=3 would give
  EXPECT_EQ(ResolveThreadCount(0), 3);
  omp_set_num_threads(all);
}

}  // namespace
}  // namespace gombf
