// The per-frame float kernels (regression/detail/vector_kernels.h) on every level this CPU runs.
#include "gombf/regression/detail/vector_kernels.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "error_message.h"
#include "gombf/core/random.h"

namespace gombf::regression_detail {
namespace {

std::vector<SimdLevel> SupportedLevels() {
  std::vector<SimdLevel> levels;
  for (SimdLevel level : {SimdLevel::kBaseline, SimdLevel::kAvx2, SimdLevel::kAvx512})
    if (CpuSupports(level)) levels.push_back(level);
  return levels;
}

std::vector<float> RandomValues(size_t count, uint64_t seed, double scale) {
  Rng rng(seed);
  std::vector<float> values(count);
  for (float& v : values) v = static_cast<float>(scale * StandardNormal(rng));
  return values;
}

TEST(VectorKernels, AffineColumnCombinationMatchesDoublePrecisionOnEveryLevel) {
  const int rows = PaddedCombineRows(3 * 342), cols = 53;
  ASSERT_EQ(rows % kCombineRowAlignment, 0);
  const std::vector<float> basis = RandomValues(static_cast<size_t>(rows) * cols, 1, 0.3);
  const std::vector<float> offset = RandomValues(rows, 2, 5.0);
  for (int count : {1, 2, 3, 5, 20}) {
    const std::vector<float> weights = RandomValues(static_cast<size_t>(cols) * count, 3 + count, 0.5);
    for (SimdLevel level : SupportedLevels()) {
      SCOPED_TRACE(::testing::Message() << SimdLevelName(level) << ", " << count << " vectors");
      std::vector<float> out(static_cast<size_t>(rows) * count, NAN);
      AffineColumnCombination(level, basis.data(), rows, cols, weights.data(), count, offset.data(), out.data());
      double worst = 0;
      for (int l = 0; l < count; ++l) {
        for (int r = 0; r < rows; ++r) {
          double expected = offset[r];
          for (int c = 0; c < cols; ++c)
            expected += double{basis[static_cast<size_t>(c) * rows + r]} * weights[static_cast<size_t>(l) * cols + c];
          worst = std::max(worst, std::abs(out[static_cast<size_t>(l) * rows + r] - expected));
        }
      }
      EXPECT_LT(worst, 2e-5);
      // Each vector's result does not depend on how many are combined with it.
      for (int l = 0; l < count; ++l) {
        std::vector<float> single(rows);
        AffineColumnCombination(level, basis.data(), rows, cols, weights.data() + static_cast<size_t>(l) * cols, 1,
                                offset.data(), single.data());
        EXPECT_TRUE(std::equal(single.begin(), single.end(), out.begin() + static_cast<size_t>(l) * rows)) << l;
      }
    }
  }
}

TEST(VectorKernels, AffineColumnCombinationRejectsUnpaddedRows) {
  std::vector<float> values(64 * 2, 1.f), out(64, 0.f);
  EXPECT_EQ(testing::ErrorMessageOf(
                [&] { AffineColumnCombination(values.data(), 33, 1, values.data(), 1, values.data(), out.data()); }),
            "vector kernels: 33 rows is not a multiple of 32");
}

TEST(VectorKernels, ProjectPointsIsThePinholeProjectionOfTheMovedPoints) {
  const int n = 77;
  const std::vector<float> x = RandomValues(n, 11, 5), y = RandomValues(n, 12, 5), z = RandomValues(n, 13, 3);
  RigidProjection projection{
      {0.96f, -0.28f, 0.f, 0.28f, 0.96f, 0.f, 0.f, 0.f, 1.f}, {1.f, -2.f, 60.f}, 1000.f, 320.f, 240.f};
  std::vector<float> u(n), v(n), depth(n);
  ProjectPoints(projection, x.data(), y.data(), z.data(), n, u.data(), v.data(), depth.data());
  for (int i = 0; i < n; ++i) {
    const double px = 0.96 * x[i] - 0.28 * y[i] + 1, py = 0.28 * x[i] + 0.96 * y[i] - 2, pz = z[i] + 60.0;
    EXPECT_NEAR(depth[i], pz, 1e-4);
    EXPECT_NEAR(u[i], 1000 * px / pz + 320, 1e-3);
    EXPECT_NEAR(v[i], 1000 * py / pz + 240, 1e-3);
  }
}

}  // namespace
}  // namespace gombf::regression_detail
