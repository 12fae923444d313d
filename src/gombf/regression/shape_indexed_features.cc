#include "gombf/regression/shape_indexed_features.h"

#include <immintrin.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "gombf/core/error.h"
#include "gombf/core/random.h"

namespace gombf {

namespace {

// Centroid at the origin, outer eye corners on the x axis 1 unit apart (left-to-right in the image).
Landmarks2D NormalizeShape(const Landmarks2D& shape) {
  Landmarks2D centred = shape.colwise() - shape.rowwise().mean();
  const Eigen::Vector2d eye_axis = centred.col(kLeftEyeOuterCorner) - centred.col(kRightEyeOuterCorner);
  const double length = eye_axis.norm();
  GOMBF_CHECK(length > 1e-9 && std::isfinite(length), "feature reference: a shape has coincident outer eye corners");
  const double c = eye_axis.x() / length, s = eye_axis.y() / length;
  Eigen::Matrix2d undo;  // rotates eye_axis onto +x and scales it to 1
  undo << c, s, -s, c;
  return (undo / length) * centred;
}

double PointSegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double u = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + u * ab - p).norm();
}

// Barycentric coordinates of p in triangle (a, b, c); any real p (outside gives negative weights).
std::array<double, 3> Barycentric(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                  const Eigen::Vector2d& c) {
  const Eigen::Vector2d v0 = b - a, v1 = c - a, v2 = p - a;
  const double det = v0.x() * v1.y() - v1.x() * v0.y();
  const double wb = (v2.x() * v1.y() - v1.x() * v2.y()) / det;
  const double wc = (v0.x() * v2.y() - v2.x() * v0.y()) / det;
  return {1.0 - wb - wc, wb, wc};
}

}  // namespace

Similarity2D FitSimilarity(const Landmarks2D& from, const Landmarks2D& to) {
  const Eigen::Vector2d mean_from = from.rowwise().mean(), mean_to = to.rowwise().mean();
  const Landmarks2D a = from.colwise() - mean_from, b = to.colwise() - mean_to;
  // Closed form: scaled rotation [p −q; q p] minimising Σ‖[p −q; q p]·a_i − b_i‖².
  const double norm2 = a.squaredNorm();
  GOMBF_CHECK(norm2 > 0, "similarity fit: the source shape is degenerate");
  const double p = (a.array() * b.array()).sum() / norm2;
  const double q = (a.row(0).array() * b.row(1).array() - a.row(1).array() * b.row(0).array()).sum() / norm2;
  Similarity2D result;
  result.scaled_rotation << p, -q, q, p;
  result.translation = mean_to - result.scaled_rotation * mean_from;
  return result;
}

FeatureReference FeatureReference::FromShapes(const std::vector<Landmarks2D>& shapes_px) {
  GOMBF_CHECK(!shapes_px.empty(), "feature reference: no training shapes");
  std::vector<Landmarks2D> normalized;
  normalized.reserve(shapes_px.size());
  for (const auto& shape : shapes_px) {
    GOMBF_CHECK(shape.allFinite(), "feature reference: a training shape has non-finite landmarks");
    normalized.push_back(NormalizeShape(shape));
  }
  // Generalised Procrustes: align every shape to the current mean by a similarity, re-average, and
  // re-normalise the mean (fixes the gauge); a few rounds converge to well below a pixel.
  Landmarks2D mean = normalized.front();
  for (int round = 0; round < 5; ++round) {
    Landmarks2D sum = Landmarks2D::Zero();
    for (const auto& shape : normalized) {
      const Similarity2D s = FitSimilarity(shape, mean);
      sum += (s.scaled_rotation * shape).colwise() + s.translation;
    }
    mean = NormalizeShape(sum / static_cast<double>(normalized.size()));
  }
  return FromMeanShape(mean);
}

FeatureReference FeatureReference::FromMeanShape(const Landmarks2D& mean_normalised) {
  FeatureReference reference;
  reference.mean_landmarks = mean_normalised;
  const Eigen::Vector2d low = mean_normalised.rowwise().minCoeff(), high = mean_normalised.rowwise().maxCoeff();
  const double margin = 0.5 * (high - low).maxCoeff() + 1.0;
  cv::Subdiv2D subdiv(cv::Rect2f(static_cast<float>(low.x() - margin), static_cast<float>(low.y() - margin),
                                 static_cast<float>(high.x() - low.x() + 2 * margin),
                                 static_cast<float>(high.y() - low.y() + 2 * margin)));
  // Subdiv2D numbers inserted points from 4 on (0..3 are its virtual outer vertices); points that
  // coincide are merged, so map every vertex back by its id.
  std::vector<int> landmark_of_vertex(4 + kNumLandmarks, -1);
  for (int i = 0; i < kNumLandmarks; ++i) {
    const int vertex = subdiv.insert(
        cv::Point2f(static_cast<float>(mean_normalised(0, i)), static_cast<float>(mean_normalised(1, i))));
    if (vertex >= 0 && vertex < static_cast<int>(landmark_of_vertex.size()) && landmark_of_vertex[vertex] < 0)
      landmark_of_vertex[vertex] = i;
  }
  std::vector<cv::Vec6f> list;
  subdiv.getTriangleList(list);
  for (const auto& t : list) {
    std::array<uint8_t, 3> triangle{};
    bool valid = true;
    for (int k = 0; k < 3 && valid; ++k) {
      int edge = 0, vertex = 0;
      const int where = subdiv.locate(cv::Point2f(t[2 * k], t[2 * k + 1]), edge, vertex);
      if (where != cv::Subdiv2D::PTLOC_VERTEX || vertex >= static_cast<int>(landmark_of_vertex.size()) ||
          landmark_of_vertex[vertex] < 0) {
        valid = false;
      } else {
        triangle[k] = static_cast<uint8_t>(landmark_of_vertex[vertex]);
      }
    }
    if (!valid) continue;
    const Eigen::Vector2d a = mean_normalised.col(triangle[0]), b = mean_normalised.col(triangle[1]),
                          c = mean_normalised.col(triangle[2]);
    const double area2 = std::abs((b - a).x() * (c - a).y() - (c - a).x() * (b - a).y());
    if (area2 < 1e-9) continue;  // degenerate sliver: useless for barycentric indexing
    reference.triangles.push_back(triangle);
  }
  GOMBF_CHECK(!reference.triangles.empty(), "feature reference: the Delaunay triangulation of the mean shape is empty");
  return reference;
}

void FeatureReference::Serialize(ByteWriter& writer) const {
  writer.PutMatrix(mean_landmarks);
  writer.PutVector(triangles);
}

FeatureReference FeatureReference::Deserialize(ByteReader& reader) {
  FeatureReference reference;
  reference.mean_landmarks = reader.GetMatrix<double>(2, kNumLandmarks, "mean landmarks");
  // Normalised coordinates (outer-eye distances about the centroid): a few units; 1000 is absurd.
  for (int i = 0; i < reference.mean_landmarks.size(); ++i)
    GOMBF_CHECK(std::abs(reference.mean_landmarks.data()[i]) <= 1000,
                "{}: mean landmarks[{}] = {} is not in [-1000, 1000]", reader.context(), i,
                reference.mean_landmarks.data()[i]);
  reference.triangles = reader.GetVector<std::array<uint8_t, 3>>();
  GOMBF_CHECK(!reference.triangles.empty(), "{}: no Delaunay triangles", reader.context());
  for (const auto& t : reference.triangles)
    for (uint8_t corner : t)
      GOMBF_CHECK(corner < kNumLandmarks, "{}: triangle corner {} is not a landmark index", reader.context(), corner);
  return reference;
}

ShapeIndexedFeatures ShapeIndexedFeatures::Sample(const FeatureReference& reference, int count, double radius,
                                                  uint64_t seed) {
  GOMBF_CHECK(count > 0 && count <= 65535, "shape-indexed features: {} points requested (1..65535)", count);
  GOMBF_CHECK(radius >= 0 && std::isfinite(radius), "shape-indexed features: radius {} must be >= 0", radius);
  GOMBF_CHECK(!reference.triangles.empty(), "shape-indexed features: the reference has no triangles");
  Rng rng(seed);
  const Landmarks2D& mean = reference.mean_landmarks;
  std::vector<ShapeIndexedPoint> points(count);
  for (auto& point : points) {
    const int landmark = UniformInt(rng, 0, kNumLandmarks - 1);
    const double r = radius * std::sqrt(UniformDouble(rng));  // uniform over the disc
    const double phi = 2 * M_PI * UniformDouble(rng);
    const Eigen::Vector2d p = mean.col(landmark) + r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    // The containing triangle, else the closest one (by distance to its boundary).
    int best = -1;
    double best_distance = std::numeric_limits<double>::infinity();
    for (int t = 0; t < static_cast<int>(reference.triangles.size()); ++t) {
      const auto& tri = reference.triangles[t];
      const Eigen::Vector2d a = mean.col(tri[0]), b = mean.col(tri[1]), c = mean.col(tri[2]);
      const auto w = Barycentric(p, a, b, c);
      double distance = 0;
      if (w[0] < 0 || w[1] < 0 || w[2] < 0)
        distance =
            std::min({PointSegmentDistance(p, a, b), PointSegmentDistance(p, b, c), PointSegmentDistance(p, c, a)});
      if (distance < best_distance) {
        best_distance = distance;
        best = t;
        if (distance == 0) break;
      }
    }
    const auto& tri = reference.triangles[best];
    const auto w = Barycentric(p, mean.col(tri[0]), mean.col(tri[1]), mean.col(tri[2]));
    point.corner = tri;
    for (int k = 0; k < 3; ++k) point.weight[k] = static_cast<float>(w[k]);
  }
  return ShapeIndexedFeatures(std::move(points));
}

Eigen::Matrix2Xd ShapeIndexedFeatures::Positions(const Landmarks2D& landmarks_px) const {
  Eigen::Matrix2Xd positions(2, size());
  for (int m = 0; m < size(); ++m) {
    const auto& point = points_[m];
    positions.col(m) = point.weight[0] * landmarks_px.col(point.corner[0]) +
                       point.weight[1] * landmarks_px.col(point.corner[1]) +
                       point.weight[2] * landmarks_px.col(point.corner[2]);
  }
  return positions;
}

ShapeIndexedFeatures::ShapeIndexedFeatures(std::vector<ShapeIndexedPoint> points) : points_(std::move(points)) {
  for (int k = 0; k < 3; ++k) {
    columns_.corner[k].reserve(points_.size());
    columns_.weight[k].reserve(points_.size());
    for (const auto& point : points_) {
      columns_.corner[k].push_back(point.corner[k]);
      columns_.weight[k].push_back(point.weight[k]);
    }
  }
}

namespace {

// The image as the extraction kernels see it.
struct GreyImage {
  const uint8_t* data;
  size_t stride;
  int width, height;
  float max_x, max_y;

  explicit GreyImage(const cv::Mat& grey)
      : data(grey.data),
        stride(grey.step[0]),
        width(grey.cols),
        height(grey.rows),
        max_x(static_cast<float>(grey.cols - 1)),
        max_y(static_cast<float>(grey.rows - 1)) {}
};

// One point: barycentric position from the landmarks, clamped to the image, bilinear grey value
// rounded to 8 bits. The vector kernel performs exactly these float operations in this order.
inline uint8_t SampleAt(const GreyImage& image, float x, float y) {
  // Clamping also maps NaN (a diverged shape) to the border: std::clamp would keep it.
  x = x > 0.f ? (x < image.max_x ? x : image.max_x) : 0.f;
  y = y > 0.f ? (y < image.max_y ? y : image.max_y) : 0.f;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, image.width - 1), y1 = std::min(y0 + 1, image.height - 1);
  const float fx = x - x0, fy = y - y0;
  const uint8_t* row0 = image.data + y0 * image.stride;
  const uint8_t* row1 = image.data + y1 * image.stride;
  const float top = row0[x0] + fx * (row0[x1] - row0[x0]);
  const float bottom = row1[x0] + fx * (row1[x1] - row1[x0]);
  return static_cast<uint8_t>(top + fy * (bottom - top) + 0.5f);
}

inline uint8_t SamplePoint(const GreyImage& image, const float* lx, const float* ly, const int32_t* const corner[3],
                           const float* const weight[3], int m) {
  const float x = weight[0][m] * lx[corner[0][m]] + weight[1][m] * lx[corner[1][m]] + weight[2][m] * lx[corner[2][m]];
  const float y = weight[0][m] * ly[corner[0][m]] + weight[1][m] * ly[corner[1][m]] + weight[2][m] * ly[corner[2][m]];
  return SampleAt(image, x, y);
}

void ExtractBaseline(const GreyImage& image, const float* lx, const float* ly, const int32_t* const corner[3],
                     const float* const weight[3], int begin, int count, uint8_t* pixels) {
  for (int m = begin; m < count; ++m) pixels[m] = SamplePoint(image, lx, ly, corner, weight, m);
}

// SampleAt for 8 positions at once, as the AVX2 kernels share it: the clamp, the bilinear weights and the
// pixel pairs by one 32-bit gather per row. A 32-bit gather at (y, x0) reads the pixels x0 and x0 + 1 of a
// row; at x0 = width − 1 the second is the next row's first, but fx = 0 there, so it does not change the
// value (as x1 = x0 in SampleAt). Returns false, writing nothing, when the last read would run past the
// image's last byte (or offsets do not fit 32 bits): the caller then takes the scalar code.
// No contraction into FMA (GCC's default for C++ where the target has it): the vector kernels must
// round exactly as SampleAt does on baseline x86-64.
struct EightSamplesAvx2 {
  bool offsets_fit;
  __m256 zero, half, max_x, max_y;
  __m256i last_row, one, stride, last_safe_start, byte_mask;
  const int* base;

  __attribute__((target("avx2,fma"))) explicit EightSamplesAvx2(const GreyImage& image) {
    const size_t last_byte = (image.height - 1) * image.stride + image.width - 1;
    offsets_fit = last_byte <= static_cast<size_t>(std::numeric_limits<int32_t>::max()) - 8;
    zero = _mm256_setzero_ps();
    half = _mm256_set1_ps(0.5f);
    max_x = _mm256_set1_ps(image.max_x);
    max_y = _mm256_set1_ps(image.max_y);
    last_row = _mm256_set1_epi32(image.height - 1);
    one = _mm256_set1_epi32(1);
    stride = _mm256_set1_epi32(static_cast<int32_t>(image.stride));
    last_safe_start = _mm256_set1_epi32(offsets_fit ? static_cast<int32_t>(last_byte) - 3 : -1);
    byte_mask = _mm256_set1_epi32(0xff);
    base = reinterpret_cast<const int*>(image.data);
  }

  __attribute__((target("avx2,fma"), optimize("fp-contract=off"), always_inline)) inline bool Sample(
      __m256 x_raw, __m256 y_raw, uint8_t* out) const {
    if (!offsets_fit) return false;
    // max(v, 0) returns 0 for NaN (the second operand), as SampleAt's comparisons do.
    const __m256 x = _mm256_min_ps(_mm256_max_ps(x_raw, zero), max_x);
    const __m256 y = _mm256_min_ps(_mm256_max_ps(y_raw, zero), max_y);
    const __m256i x0 = _mm256_cvttps_epi32(x), y0 = _mm256_cvttps_epi32(y);
    const __m256i y1 = _mm256_min_epi32(_mm256_add_epi32(y0, one), last_row);
    const __m256i start0 = _mm256_add_epi32(_mm256_mullo_epi32(y0, stride), x0);
    const __m256i start1 = _mm256_add_epi32(_mm256_mullo_epi32(y1, stride), x0);
    if (_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(start1, last_safe_start))) != 0) return false;
    const __m256 fx = _mm256_sub_ps(x, _mm256_cvtepi32_ps(x0)), fy = _mm256_sub_ps(y, _mm256_cvtepi32_ps(y0));
    const __m256i row0 = _mm256_i32gather_epi32(base, start0, 1), row1 = _mm256_i32gather_epi32(base, start1, 1);
    const __m256i p00 = _mm256_and_si256(row0, byte_mask),
                  p01 = _mm256_and_si256(_mm256_srli_epi32(row0, 8), byte_mask);
    const __m256i p10 = _mm256_and_si256(row1, byte_mask),
                  p11 = _mm256_and_si256(_mm256_srli_epi32(row1, 8), byte_mask);
    const __m256 top =
        _mm256_add_ps(_mm256_cvtepi32_ps(p00), _mm256_mul_ps(fx, _mm256_cvtepi32_ps(_mm256_sub_epi32(p01, p00))));
    const __m256 bottom =
        _mm256_add_ps(_mm256_cvtepi32_ps(p10), _mm256_mul_ps(fx, _mm256_cvtepi32_ps(_mm256_sub_epi32(p11, p10))));
    const __m256 value = _mm256_add_ps(_mm256_add_ps(top, _mm256_mul_ps(fy, _mm256_sub_ps(bottom, top))), half);
    const __m256i rounded = _mm256_cvttps_epi32(value);
    const __m128i words = _mm_packus_epi32(_mm256_castsi256_si128(rounded), _mm256_extracti128_si256(rounded, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_packus_epi16(words, words));
    return true;
  }
};

// w0·a + w1·b + w2·c for 8 lanes, in SamplePoint's order (no FMA, see EightSamplesAvx2): one place for
// the order both AVX2 kernels must keep to give its bytes.
__attribute__((target("avx2,fma"), optimize("fp-contract=off"), always_inline)) inline __m256 WeightedCorners(
    __m256 w0, __m256 a, __m256 w1, __m256 b, __m256 w2, __m256 c) {
  return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(w0, a), _mm256_mul_ps(w1, b)), _mm256_mul_ps(w2, c));
}

// 8 points per step: the landmark coordinates of their corners by gathers, then EightSamplesAvx2; a group
// it refuses takes SamplePoint.
__attribute__((target("avx2,fma"), optimize("fp-contract=off"))) void ExtractAvx2(const GreyImage& image,
                                                                                  const float* lx, const float* ly,
                                                                                  const int32_t* const corner[3],
                                                                                  const float* const weight[3],
                                                                                  int count, uint8_t* pixels) {
  const EightSamplesAvx2 sampler(image);
  int m = 0;
  for (; m + 8 <= count; m += 8) {
    __m256 w[3];
    __m256i c[3];
    for (int k = 0; k < 3; ++k) {
      w[k] = _mm256_loadu_ps(weight[k] + m);
      c[k] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(corner[k] + m));
    }
    const __m256 x = WeightedCorners(w[0], _mm256_i32gather_ps(lx, c[0], 4), w[1], _mm256_i32gather_ps(lx, c[1], 4),
                                     w[2], _mm256_i32gather_ps(lx, c[2], 4));
    const __m256 y = WeightedCorners(w[0], _mm256_i32gather_ps(ly, c[0], 4), w[1], _mm256_i32gather_ps(ly, c[1], 4),
                                     w[2], _mm256_i32gather_ps(ly, c[2], 4));
    if (!sampler.Sample(x, y, pixels + m)) ExtractBaseline(image, lx, ly, corner, weight, m, m + 8, pixels);
  }
  ExtractBaseline(image, lx, ly, corner, weight, m, count, pixels);
}

// ExtractBatch's kernel: 8 shapes per step of one point. lx / ly hold the landmarks landmark-major
// (lx[i · lanes + n], lanes a multiple of 8), so a point's corners are three plain loads per coordinate
// where ExtractAvx2 gathers them; the weighted sum is SamplePoint's, in its order. A group
// EightSamplesAvx2 refuses takes SampleAt lane by lane.
__attribute__((target("avx2,fma"), optimize("fp-contract=off"))) void ExtractBatchAvx2(
    const GreyImage& image, const float* lx, const float* ly, int lanes, const int32_t* const corner[3],
    const float* const weight[3], int points, uint8_t* pixels, int stride) {
  const EightSamplesAvx2 sampler(image);
  for (int m = 0; m < points; ++m) {
    const __m256 w0 = _mm256_set1_ps(weight[0][m]), w1 = _mm256_set1_ps(weight[1][m]),
                 w2 = _mm256_set1_ps(weight[2][m]);
    const size_t a = static_cast<size_t>(corner[0][m]) * lanes, b = static_cast<size_t>(corner[1][m]) * lanes,
                 c = static_cast<size_t>(corner[2][m]) * lanes;
    uint8_t* out = pixels + static_cast<size_t>(m) * stride;
    for (int n = 0; n < lanes; n += 8) {
      const __m256 x = WeightedCorners(w0, _mm256_loadu_ps(lx + a + n), w1, _mm256_loadu_ps(lx + b + n), w2,
                                       _mm256_loadu_ps(lx + c + n));
      const __m256 y = WeightedCorners(w0, _mm256_loadu_ps(ly + a + n), w1, _mm256_loadu_ps(ly + b + n), w2,
                                       _mm256_loadu_ps(ly + c + n));
      if (sampler.Sample(x, y, out + n)) continue;
      alignas(32) float xs[8], ys[8];
      _mm256_store_ps(xs, x);
      _mm256_store_ps(ys, y);
      for (int j = 0; j < 8; ++j) out[n + j] = SampleAt(image, xs[j], ys[j]);
    }
  }
}

// GCC 12's AVX-512 headers start conversions from _mm512_undefined_*(), which -Wmaybe-uninitialized
// reports at -O3 (a known false positive); the kernels below read no uninitialized value.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// Looks up table[index] for 16 indices < 80 held in 5 registers (the 68 landmark coordinates, padded):
// three register permutes instead of a memory gather.
__attribute__((target("avx512f"), optimize("fp-contract=off"))) inline __m512 LookUp80(const __m512 table[5],
                                                                                       __m512i index) {
  __m512 value = _mm512_permutex2var_ps(table[0], index, table[1]);
  value = _mm512_mask_mov_ps(value, _mm512_cmpge_epi32_mask(index, _mm512_set1_epi32(32)),
                             _mm512_permutex2var_ps(table[2], index, table[3]));
  return _mm512_mask_mov_ps(value, _mm512_cmpge_epi32_mask(index, _mm512_set1_epi32(64)),
                            _mm512_permutexvar_ps(index, table[4]));
}

// 16 points per step; the same operations as SamplePoint (see ExtractAvx2 for the pixel reads).
__attribute__((target("avx512f,avx512bw,avx512vl"), optimize("fp-contract=off"))) void ExtractAvx512(
    const GreyImage& image, const float* lx, const float* ly, const int32_t* const corner[3],
    const float* const weight[3], int count, uint8_t* pixels) {
  const size_t last_byte = (image.height - 1) * image.stride + image.width - 1;
  if (last_byte > static_cast<size_t>(std::numeric_limits<int32_t>::max()) - 8)
    return ExtractBaseline(image, lx, ly, corner, weight, 0, count, pixels);
  static_assert(kNumLandmarks <= 80);
  alignas(64) float padded_x[80] = {}, padded_y[80] = {};
  std::copy_n(lx, kNumLandmarks, padded_x);
  std::copy_n(ly, kNumLandmarks, padded_y);
  __m512 table_x[5], table_y[5];
  for (int i = 0; i < 5; ++i) {
    table_x[i] = _mm512_load_ps(padded_x + 16 * i);
    table_y[i] = _mm512_load_ps(padded_y + 16 * i);
  }
  const __m512 zero = _mm512_setzero_ps(), half = _mm512_set1_ps(0.5f);
  const __m512 max_x = _mm512_set1_ps(image.max_x), max_y = _mm512_set1_ps(image.max_y);
  const __m512i last_row = _mm512_set1_epi32(image.height - 1), one = _mm512_set1_epi32(1);
  const __m512i stride = _mm512_set1_epi32(static_cast<int32_t>(image.stride));
  const __m512i last_safe_start = _mm512_set1_epi32(static_cast<int32_t>(last_byte) - 3);
  const __m512i byte_mask = _mm512_set1_epi32(0xff);
  int m = 0;
  for (; m + 16 <= count; m += 16) {
    __m512 w[3];
    __m512i c[3];
    for (int k = 0; k < 3; ++k) {
      w[k] = _mm512_loadu_ps(weight[k] + m);
      c[k] = _mm512_loadu_si512(corner[k] + m);
    }
    __m512 x = _mm512_add_ps(
        _mm512_add_ps(_mm512_mul_ps(w[0], LookUp80(table_x, c[0])), _mm512_mul_ps(w[1], LookUp80(table_x, c[1]))),
        _mm512_mul_ps(w[2], LookUp80(table_x, c[2])));
    __m512 y = _mm512_add_ps(
        _mm512_add_ps(_mm512_mul_ps(w[0], LookUp80(table_y, c[0])), _mm512_mul_ps(w[1], LookUp80(table_y, c[1]))),
        _mm512_mul_ps(w[2], LookUp80(table_y, c[2])));
    x = _mm512_min_ps(_mm512_max_ps(x, zero), max_x);
    y = _mm512_min_ps(_mm512_max_ps(y, zero), max_y);
    const __m512i x0 = _mm512_cvttps_epi32(x), y0 = _mm512_cvttps_epi32(y);
    const __m512i y1 = _mm512_min_epi32(_mm512_add_epi32(y0, one), last_row);
    const __m512i start0 = _mm512_add_epi32(_mm512_mullo_epi32(y0, stride), x0);
    const __m512i start1 = _mm512_add_epi32(_mm512_mullo_epi32(y1, stride), x0);
    if (_mm512_cmpgt_epi32_mask(start1, last_safe_start) != 0) {
      ExtractBaseline(image, lx, ly, corner, weight, m, m + 16, pixels);
      continue;
    }
    const __m512 fx = _mm512_sub_ps(x, _mm512_cvtepi32_ps(x0)), fy = _mm512_sub_ps(y, _mm512_cvtepi32_ps(y0));
    const __m512i row0 = _mm512_i32gather_epi32(start0, image.data, 1);
    const __m512i row1 = _mm512_i32gather_epi32(start1, image.data, 1);
    const __m512i p00 = _mm512_and_si512(row0, byte_mask),
                  p01 = _mm512_and_si512(_mm512_srli_epi32(row0, 8), byte_mask);
    const __m512i p10 = _mm512_and_si512(row1, byte_mask),
                  p11 = _mm512_and_si512(_mm512_srli_epi32(row1, 8), byte_mask);
    const __m512 top =
        _mm512_add_ps(_mm512_cvtepi32_ps(p00), _mm512_mul_ps(fx, _mm512_cvtepi32_ps(_mm512_sub_epi32(p01, p00))));
    const __m512 bottom =
        _mm512_add_ps(_mm512_cvtepi32_ps(p10), _mm512_mul_ps(fx, _mm512_cvtepi32_ps(_mm512_sub_epi32(p11, p10))));
    const __m512 value = _mm512_add_ps(_mm512_add_ps(top, _mm512_mul_ps(fy, _mm512_sub_ps(bottom, top))), half);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(pixels + m), _mm512_cvtepi32_epi8(_mm512_cvttps_epi32(value)));
  }
  ExtractBaseline(image, lx, ly, corner, weight, m, count, pixels);
}
#pragma GCC diagnostic pop

}  // namespace

void ShapeIndexedFeatures::Extract(const cv::Mat& grey, const Landmarks2D& landmarks_px, uint8_t* pixels) const {
  Extract(HostSimdLevel(), grey, landmarks_px, pixels);
}

void ShapeIndexedFeatures::Extract(SimdLevel level, const cv::Mat& grey, const Landmarks2D& landmarks_px,
                                   uint8_t* pixels) const {
  GOMBF_CHECK(grey.type() == CV_8UC1 && !grey.empty(), "shape-indexed features: the image must be 8-bit grey");
  GOMBF_CHECK(CpuSupports(level), "shape-indexed features: this CPU cannot run the {} kernel", SimdLevelName(level));
  const GreyImage image(grey);
  // Landmarks as floats once: the inner loop then is 6 multiply-adds and 4 pixel reads per point.
  float lx[kNumLandmarks], ly[kNumLandmarks];
  for (int i = 0; i < kNumLandmarks; ++i) {
    lx[i] = static_cast<float>(landmarks_px(0, i));
    ly[i] = static_cast<float>(landmarks_px(1, i));
  }
  const int32_t* const corner[3] = {columns_.corner[0].data(), columns_.corner[1].data(), columns_.corner[2].data()};
  const float* const weight[3] = {columns_.weight[0].data(), columns_.weight[1].data(), columns_.weight[2].data()};
  switch (level) {
    case SimdLevel::kAvx512: return ExtractAvx512(image, lx, ly, corner, weight, size(), pixels);
    case SimdLevel::kAvx2: return ExtractAvx2(image, lx, ly, corner, weight, size(), pixels);
    case SimdLevel::kBaseline: return ExtractBaseline(image, lx, ly, corner, weight, 0, size(), pixels);
  }
}

void ShapeIndexedFeatures::ExtractBatch(const cv::Mat& grey, std::span<const Landmarks2D> landmarks_px, uint8_t* pixels,
                                        int stride, BatchScratch& scratch) const {
  ExtractBatch(HostSimdLevel(), grey, landmarks_px, pixels, stride, scratch);
}

void ShapeIndexedFeatures::ExtractBatch(SimdLevel level, const cv::Mat& grey, std::span<const Landmarks2D> landmarks_px,
                                        uint8_t* pixels, int stride, BatchScratch& scratch) const {
  const int count = static_cast<int>(landmarks_px.size());
  const int lanes = (count + 7) / 8 * 8;
  GOMBF_CHECK(stride >= lanes, "shape-indexed features: stride {} for {} shapes (needs at least {})", stride, count,
              lanes);
  if (count == 0) return;
  if (level != SimdLevel::kAvx2) {
    // The per-shape kernel of the level (AVX-512's looks the landmarks up in registers already), then
    // the transpose.
    const int M = size();
    scratch.rows.resize(static_cast<size_t>(count) * M);
    for (int n = 0; n < count; ++n)
      Extract(level, grey, landmarks_px[n], scratch.rows.data() + static_cast<size_t>(n) * M);
    for (int n = 0; n < count; ++n)
      for (int m = 0; m < M; ++m)
        pixels[static_cast<size_t>(m) * stride + n] = scratch.rows[static_cast<size_t>(n) * M + m];
    return;
  }
  GOMBF_CHECK(grey.type() == CV_8UC1 && !grey.empty(), "shape-indexed features: the image must be 8-bit grey");
  GOMBF_CHECK(CpuSupports(level), "shape-indexed features: this CPU cannot run the {} kernel", SimdLevelName(level));
  // Padding lanes at (0, 0): in the image, and their values are never read.
  scratch.x.assign(static_cast<size_t>(kNumLandmarks) * lanes, 0.f);
  scratch.y.assign(static_cast<size_t>(kNumLandmarks) * lanes, 0.f);
  for (int n = 0; n < count; ++n)
    for (int i = 0; i < kNumLandmarks; ++i) {
      scratch.x[static_cast<size_t>(i) * lanes + n] = static_cast<float>(landmarks_px[n](0, i));
      scratch.y[static_cast<size_t>(i) * lanes + n] = static_cast<float>(landmarks_px[n](1, i));
    }
  const int32_t* const corner[3] = {columns_.corner[0].data(), columns_.corner[1].data(), columns_.corner[2].data()};
  const float* const weight[3] = {columns_.weight[0].data(), columns_.weight[1].data(), columns_.weight[2].data()};
  ExtractBatchAvx2(GreyImage(grey), scratch.x.data(), scratch.y.data(), lanes, corner, weight, size(), pixels, stride);
}

void ShapeIndexedFeatures::Serialize(ByteWriter& writer) const {
  // Field by field: the struct has padding, whose bytes must not reach the file (bit-exact output).
  writer.Put<uint32_t>(static_cast<uint32_t>(points_.size()));
  for (const auto& point : points_) {
    for (uint8_t corner : point.corner) writer.Put<uint8_t>(corner);
    for (float weight : point.weight) writer.Put<float>(weight);
  }
}

ShapeIndexedFeatures ShapeIndexedFeatures::Deserialize(ByteReader& reader) {
  const uint32_t count = reader.Get<uint32_t>();
  GOMBF_CHECK(count > 0 && count <= 65535 && count * 15ull <= reader.Remaining(),
              "{}: {} feature points do not fit ({} bytes left)", reader.context(), count, reader.Remaining());
  std::vector<ShapeIndexedPoint> points(count);
  for (auto& point : points) {
    for (auto& corner : point.corner) {
      corner = reader.Get<uint8_t>();
      GOMBF_CHECK(corner < kNumLandmarks, "{}: feature corner {} is not a landmark index", reader.context(), corner);
    }
    for (auto& weight : point.weight) weight = reader.Get<float>();
    const float sum = point.weight[0] + point.weight[1] + point.weight[2];
    GOMBF_CHECK(std::isfinite(sum) && std::abs(sum - 1.f) < 1e-3f, "{}: feature weights sum to {}, not 1",
                reader.context(), sum);
  }
  return ShapeIndexedFeatures(std::move(points));
}

}  // namespace gombf
