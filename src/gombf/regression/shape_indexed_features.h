// Shape-indexed pixel features (paper IV.C.3, after Cao et al. [2]): M feature points sampled around
// the landmarks of a reference shape, each stored as a Delaunay triangle of the 68 landmarks plus
// barycentric coordinates. At run time a point is re-placed on the current landmarks by the same
// barycentric weights, so the features follow any similarity (indeed any affine) motion of the face.
#pragma once

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "gombf/core/binary_file.h"
#include "gombf/core/landmarks.h"
#include "gombf/core/simd_level.h"

namespace gombf {

// The mean training shape in a normalised frame (similarity-aligned: centroid at the origin, outer eye
// corners 1 unit apart, eyes horizontal) and its Delaunay triangulation.
struct FeatureReference {
  Landmarks2D mean_landmarks = Landmarks2D::Zero();  // normalised frame (unit outer-eye distance)
  std::vector<std::array<uint8_t, 3>> triangles;     // landmark indices, from cv::Subdiv2D

  // Generalised Procrustes mean of the given shapes (each in pixels), then Delaunay.
  static FeatureReference FromShapes(const std::vector<Landmarks2D>& shapes_px);
  // Delaunay triangulation of given normalised landmarks.
  static FeatureReference FromMeanShape(const Landmarks2D& mean_normalised);

  void Serialize(ByteWriter& writer) const;
  static FeatureReference Deserialize(ByteReader& reader);
};

// One feature point: pixel = Σ weight[k] · landmark[corner[k]]. Weights sum to 1; a point outside the
// landmarks' hull uses its closest triangle, so some weights may be (slightly) negative.
struct ShapeIndexedPoint {
  std::array<uint8_t, 3> corner{};
  std::array<float, 3> weight{};
};

class ShapeIndexedFeatures {
 public:
  ShapeIndexedFeatures() = default;
  explicit ShapeIndexedFeatures(std::vector<ShapeIndexedPoint> points);

  // M points: each around a uniformly chosen landmark of the reference mean shape, offset uniformly in a
  // disc of `radius` (in outer-eye distances), indexed by its closest Delaunay triangle. Seeded.
  static ShapeIndexedFeatures Sample(const FeatureReference& reference, int count, double radius, uint64_t seed);

  int size() const { return static_cast<int>(points_.size()); }
  const std::vector<ShapeIndexedPoint>& points() const { return points_; }

  // Where the points fall for given landmarks (2×M, pixels).
  Eigen::Matrix2Xd Positions(const Landmarks2D& landmarks_px) const;
  // Grey values (bilinear, rounded to 8 bits) at the points for the given landmarks; `grey` is CV_8UC1.
  // Points outside the image read the nearest border pixel. Writes size() bytes; no allocation. Runs
  // 8 points at a time with AVX2 gathers where the CPU has them (core/simd_level.h); every level gives
  // the same bytes (the same float operations in the same order).
  void Extract(const cv::Mat& grey, const Landmarks2D& landmarks_px, uint8_t* pixels) const;
  void Extract(SimdLevel level, const cv::Mat& grey, const Landmarks2D& landmarks_px, uint8_t* pixels) const;

  // Buffers of ExtractBatch, reused between calls (one per thread).
  struct BatchScratch {
    std::vector<float> x, y;    // the shapes' landmarks, landmark-major: x[i · lanes + n]
    std::vector<uint8_t> rows;  // levels without the batch kernel: shape-major pixels before transposing
  };
  // Extract for several shapes of one image (the tracker's starts), written feature-major:
  // pixels[m · stride + n] is point m of shape n, with stride ≥ the shape count rounded up to 8 (the
  // lanes past the count get unspecified values). Every byte equals Extract's for that shape and level.
  // The AVX2 kernel takes 8 shapes per point, so the landmark coordinates are plain vector loads
  // instead of gathers, and the stage's node tests read the layout as it is (no transpose).
  void ExtractBatch(const cv::Mat& grey, std::span<const Landmarks2D> landmarks_px, uint8_t* pixels, int stride,
                    BatchScratch& scratch) const;
  void ExtractBatch(SimdLevel level, const cv::Mat& grey, std::span<const Landmarks2D> landmarks_px, uint8_t* pixels,
                    int stride, BatchScratch& scratch) const;

  void Serialize(ByteWriter& writer) const;
  static ShapeIndexedFeatures Deserialize(ByteReader& reader);

 private:
  std::vector<ShapeIndexedPoint> points_;
  // The same points as columns (structure of arrays) for the vector kernel's gathers.
  struct Columns {
    std::array<std::vector<int32_t>, 3> corner;
    std::array<std::vector<float>, 3> weight;
  };
  Columns columns_;
};

// The similarity (scale·rotation, translation) that maps `from` onto `to` best in least squares.
struct Similarity2D {
  Eigen::Matrix2d scaled_rotation = Eigen::Matrix2d::Identity();
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
  Eigen::Vector2d Apply(const Eigen::Vector2d& p) const { return scaled_rotation * p + translation; }
};
Similarity2D FitSimilarity(const Landmarks2D& from, const Landmarks2D& to);

}  // namespace gombf
