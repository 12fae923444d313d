#include "gombf/evaluation/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gombf/core/error.h"

namespace gombf {

namespace {
void CheckNoNaN(std::span<const double> errors) {
  for (size_t i = 0; i < errors.size(); ++i)
    GOMBF_CHECK(!std::isnan(errors[i]), "error of frame {} is NaN (a prediction with non-finite points?)", i);
}
}  // namespace

FrameError ComputeFrameError(const Landmarks2D& prediction, const Landmarks2D& truth) {
  GOMBF_CHECK(OuterEyeCornerDistance(truth) > 0, "ground truth has coincident outer eye corners (points 37 and 46)");
  GOMBF_CHECK(prediction.allFinite(), "prediction has non-finite landmarks");
  return {NormalizedLandmarkError(prediction, truth, LandmarkSubset::k66),
          NormalizedLandmarkError(prediction, truth, LandmarkSubset::k68)};
}

FrameError MissingFrameError() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {inf, inf};
}

double AreaUnderCed(std::span<const double> errors, double threshold) {
  GOMBF_CHECK(threshold > 0, "AUC threshold must be positive, got {}", threshold);
  CheckNoNaN(errors);
  if (errors.empty()) return std::numeric_limits<double>::quiet_NaN();
  // ∫₀ᵀ CED(e) de / T = (1/N) Σᵢ ∫₀ᵀ [eᵢ ≤ e] de / T = (1/N) Σᵢ max(0, T − eᵢ) / T.
  double sum = 0;
  for (double e : errors) sum += std::max(0.0, threshold - e) / threshold;
  return sum / static_cast<double>(errors.size());
}

ErrorStatistics SummariseErrors(std::span<const double> errors, double threshold) {
  CheckNoNaN(errors);
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  ErrorStatistics stats;
  stats.threshold = threshold;
  stats.frames = errors.size();
  double sum = 0;
  size_t failures = 0;
  for (double e : errors) {
    if (std::isinf(e))
      ++stats.missing;
    else
      sum += e;
    if (e > threshold) ++failures;
  }
  const size_t predicted = stats.frames - stats.missing;
  stats.mean = predicted ? sum / static_cast<double>(predicted) : nan;
  if (errors.empty()) {
    stats.median = stats.auc = stats.failure_share = nan;
    return stats;
  }
  std::vector<double> sorted(errors.begin(), errors.end());
  std::sort(sorted.begin(), sorted.end());
  const size_t n = sorted.size();
  stats.median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  stats.auc = AreaUnderCed(errors, threshold);
  stats.failure_share = static_cast<double>(failures) / static_cast<double>(n);
  return stats;
}

CedCurve CumulativeErrorDistribution(std::span<const double> errors, double max_error, int steps) {
  GOMBF_CHECK(max_error > 0 && steps >= 2, "CED needs max_error > 0 and at least 2 steps (got {}, {})", max_error,
              steps);
  CheckNoNaN(errors);
  std::vector<double> sorted(errors.begin(), errors.end());
  std::sort(sorted.begin(), sorted.end());
  CedCurve curve;
  for (int i = 0; i < steps; ++i) {
    const double e = max_error * i / (steps - 1);
    const size_t below = std::upper_bound(sorted.begin(), sorted.end(), e) - sorted.begin();
    curve.error.push_back(e);
    curve.fraction.push_back(sorted.empty() ? 0.0 : static_cast<double>(below) / static_cast<double>(sorted.size()));
  }
  return curve;
}

}  // namespace gombf
