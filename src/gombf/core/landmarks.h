// The iBUG 68-point landmark convention used on every input and output, and the error metric.
#pragma once

#include <Eigen/Core>

#include <array>
#include <span>

namespace gombf {

inline constexpr int kNumLandmarks = 68;
// Points as columns, in pixels (x right, y down) unless a name says otherwise.
using Landmarks2D = Eigen::Matrix<double, 2, kNumLandmarks>;
using Landmarks3D = Eigen::Matrix<double, 3, kNumLandmarks>;

// 0-based indices (the iBUG documents count from 1).
inline constexpr int kLeftOuterEyeCorner = 36;   // point 37
inline constexpr int kRightOuterEyeCorner = 45;  // point 46
inline constexpr int kChin = 8;                  // point 9
inline constexpr int kNoseTip = 30;              // point 31
inline constexpr int kNumJawLandmarks = 17;      // points 1..17 are the jaw line (contour)
inline constexpr int kInnerMouthCornerLeft = 60;   // point 61, left out of the 66-point metric
inline constexpr int kInnerMouthCornerRight = 64;  // point 65, left out of the 66-point metric

// Which point mirrors which under a left/right flip (iBUG order).
const std::array<int, kNumLandmarks>& MirroredLandmarkIndex();
// The landmarks of the image flipped left-right (width `image_width`, top-left pixel centre at
// `pixel_origin`): x → (width − 1 + 2·origin) − x, and each point takes its mirror partner's place.
Landmarks2D MirrorLandmarks(const Landmarks2D& landmarks, int image_width, double pixel_origin);

enum class LandmarkSubset { k68, k66 };
// Indices of the points the metric uses for a subset.
std::span<const int> LandmarkIndices(LandmarkSubset subset);

// Mean point-to-point distance over the subset divided by the outer-eye-corner distance of `truth`.
double NormalizedLandmarkError(const Landmarks2D& prediction, const Landmarks2D& truth,
                               LandmarkSubset subset = LandmarkSubset::k66);
double OuterEyeCornerDistance(const Landmarks2D& landmarks);

}  // namespace gombf
