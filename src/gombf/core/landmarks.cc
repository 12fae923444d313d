#include "gombf/core/landmarks.h"

#include <vector>

namespace gombf {

const std::array<int, kNumLandmarks>& MirroredLandmarkIndex() {
  static const std::array<int, kNumLandmarks> mirror = [] {
    std::array<int, kNumLandmarks> m{};
    auto pair = [&m](int a, int b) {
      m[a] = b;
      m[b] = a;
    };
    for (int i = 0; i < 17; ++i) m[i] = 16 - i;        // jaw
    for (int i = 0; i < 5; ++i) pair(17 + i, 26 - i);  // brows
    for (int i = 27; i <= 30; ++i) m[i] = i;           // nose bridge
    pair(31, 35);
    pair(32, 34);
    m[33] = 33;  // nostrils
    pair(36, 45);
    pair(37, 44);
    pair(38, 43);
    pair(39, 42);
    pair(40, 47);
    pair(41, 46);  // eyes
    pair(48, 54);
    pair(49, 53);
    pair(50, 52);
    m[51] = 51;  // outer lip, top
    pair(55, 59);
    pair(56, 58);
    m[57] = 57;  // outer lip, bottom
    pair(60, 64);
    pair(61, 63);
    m[62] = 62;  // inner lip, top
    pair(65, 67);
    m[66] = 66;  // inner lip, bottom
    return m;
  }();
  return mirror;
}

Landmarks2D MirrorLandmarks(const Landmarks2D& landmarks, int image_width, double pixel_origin) {
  const double flip = image_width - 1 + 2 * pixel_origin;
  const auto& partner = MirroredLandmarkIndex();
  Landmarks2D mirrored;
  for (int i = 0; i < kNumLandmarks; ++i) {
    mirrored(0, i) = flip - landmarks(0, partner[i]);
    mirrored(1, i) = landmarks(1, partner[i]);
  }
  return mirrored;
}

std::span<const int> LandmarkIndices(LandmarkSubset subset) {
  static const std::vector<int> all = [] {
    std::vector<int> v(kNumLandmarks);
    for (int i = 0; i < kNumLandmarks; ++i) v[i] = i;
    return v;
  }();
  static const std::vector<int> without_inner_corners = [] {
    std::vector<int> v;
    for (int i = 0; i < kNumLandmarks; ++i)
      if (i != kRightInnerMouthCorner && i != kLeftInnerMouthCorner) v.push_back(i);
    return v;
  }();
  return subset == LandmarkSubset::k68 ? std::span<const int>(all) : std::span<const int>(without_inner_corners);
}

double OuterEyeCornerDistance(const Landmarks2D& landmarks) {
  return (landmarks.col(kRightEyeOuterCorner) - landmarks.col(kLeftEyeOuterCorner)).norm();
}

double NormalizedLandmarkError(const Landmarks2D& prediction, const Landmarks2D& truth, LandmarkSubset subset) {
  const auto indices = LandmarkIndices(subset);
  double sum = 0.0;
  for (int i : indices) sum += (prediction.col(i) - truth.col(i)).norm();
  return sum / static_cast<double>(indices.size()) / OuterEyeCornerDistance(truth);
}

}  // namespace gombf
