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

// Left and right, in every name and comment of gombf, are the subject's: as in the model frame (+x is
// the subject's left), ICT's `_L` expressions and ARKit's `…Left` blendshapes. In a frontal image the
// subject's right is on the image's left: iBUG point 37, the subject's right eye's outer corner, is
// the outer eye corner nearer the image's left edge. "Image left/right" is always said in full.
//
// 0-based indices (the iBUG documents count from 1).
inline constexpr int kRightEyeOuterCorner = 36;    // point 37
inline constexpr int kLeftEyeOuterCorner = 45;     // point 46
inline constexpr int kChin = 8;                    // point 9
inline constexpr int kNoseTip = 30;                // point 31
inline constexpr int kNumJawLandmarks = 17;        // points 1..17 are the jaw line (contour)
inline constexpr int kRightInnerMouthCorner = 60;  // point 61, not in the 66-point metric
inline constexpr int kLeftInnerMouthCorner = 64;   // point 65, not in the 66-point metric

// Which point mirrors which when the image is flipped (iBUG order).
const std::array<int, kNumLandmarks>& MirroredLandmarkIndex();
// The landmarks of the image flipped horizontally (width `image_width`, top-left pixel centre at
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
