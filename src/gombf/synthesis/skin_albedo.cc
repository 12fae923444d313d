#include "gombf/synthesis/skin_albedo.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "gombf/core/error.h"
#include "gombf/render/face_renderer.h"

namespace gombf {

namespace {

float Hash01(int64_t x, int64_t y, int64_t z, uint64_t seed) {
  uint64_t h = SeedForItem(seed, static_cast<uint64_t>(x) * 0x9E3779B1ull ^ static_cast<uint64_t>(y) * 0x85EBCA77ull,
                           static_cast<uint64_t>(z));
  return static_cast<float>(h >> 40) * (1.0f / 16777216.0f);
}

float Smooth(float t) { return t * t * (3.0f - 2.0f * t); }
// 0 at `edge0`, 1 at `edge1` (either order), smooth in between.
float SmoothStep(float edge0, float edge1, float x) {
  const float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
  return Smooth(t);
}

Eigen::Vector3f Mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float t) { return a + t * (b - a); }

// Distance in the xy plane from p to the polyline through `points`.
float PolylineDistance(const Eigen::Vector2f& p, const std::vector<Eigen::Vector2f>& points, float* along = nullptr) {
  float best = std::numeric_limits<float>::infinity(), best_along = 0;
  float length_so_far = 0, total = 0;
  for (size_t i = 0; i + 1 < points.size(); ++i) total += (points[i + 1] - points[i]).norm();
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    const Eigen::Vector2f a = points[i], d = points[i + 1] - points[i];
    const float segment = d.norm();
    const float t = std::clamp((p - a).dot(d) / std::max(1e-6f, d.squaredNorm()), 0.0f, 1.0f);
    const float distance = (p - (a + t * d)).norm();
    if (distance < best) {
      best = distance;
      best_along = (length_so_far + t * segment) / std::max(total, 1e-6f);
    }
    length_so_far += segment;
  }
  if (along) *along = best_along;
  return best;
}

}  // namespace

float ValueNoise3(const Eigen::Vector3f& point, float frequency, uint64_t seed) {
  const Eigen::Vector3f q = point * frequency;
  const Eigen::Vector3f base = q.array().floor();
  const Eigen::Vector3f f = q - base;
  const int64_t x = static_cast<int64_t>(base.x()), y = static_cast<int64_t>(base.y()),
                z = static_cast<int64_t>(base.z());
  const float u = Smooth(f.x()), v = Smooth(f.y()), w = Smooth(f.z());
  float corners[8];
  for (int c = 0; c < 8; ++c) corners[c] = Hash01(x + (c & 1), y + ((c >> 1) & 1), z + (c >> 2), seed);
  const float x00 = corners[0] + u * (corners[1] - corners[0]), x10 = corners[2] + u * (corners[3] - corners[2]);
  const float x01 = corners[4] + u * (corners[5] - corners[4]), x11 = corners[6] + u * (corners[7] - corners[6]);
  const float y0 = x00 + v * (x10 - x00), y1 = x01 + v * (x11 - x01);
  return 2.0f * (y0 + w * (y1 - y0)) - 1.0f;
}

SkinAppearance SkinAppearance::Sample(Rng& rng) {
  SkinAppearance a;
  // Tone from very light to very dark (linear RGB), with a small hue jitter.
  const Eigen::Vector3f light(0.80f, 0.58f, 0.47f), medium(0.52f, 0.32f, 0.22f), dark(0.16f, 0.085f, 0.055f);
  const float tone = static_cast<float>(UniformDouble(rng));
  a.skin = tone < 0.5f ? Mix(light, medium, tone * 2.0f) : Mix(medium, dark, (tone - 0.5f) * 2.0f);
  a.skin =
      a.skin.cwiseProduct(Eigen::Vector3f(float(UniformDouble(rng, 0.93, 1.07)), float(UniformDouble(rng, 0.95, 1.05)),
                                          float(UniformDouble(rng, 0.9, 1.1))));
  a.lips =
      a.skin.cwiseProduct(Eigen::Vector3f(float(UniformDouble(rng, 0.72, 0.9)), float(UniformDouble(rng, 0.42, 0.6)),
                                          float(UniformDouble(rng, 0.45, 0.62))));
  const Eigen::Vector3f hair_colours[] = {{0.02f, 0.015f, 0.012f}, {0.06f, 0.035f, 0.02f}, {0.16f, 0.09f, 0.045f},
                                          {0.42f, 0.30f, 0.16f},   {0.30f, 0.10f, 0.04f},  {0.35f, 0.34f, 0.33f}};
  a.hair = hair_colours[UniformInt(rng, 0, 5)] * float(UniformDouble(rng, 0.8, 1.2));
  a.blotchiness = static_cast<float>(UniformDouble(rng, 0.03, 0.12));
  a.cheek_redness = static_cast<float>(UniformDouble(rng, 0.0, 0.35));
  a.brow_density = static_cast<float>(UniformDouble(rng, 0.5, 1.0));
  a.stubble = UniformDouble(rng) < 0.3 ? static_cast<float>(UniformDouble(rng, 0.3, 0.9)) : 0.0f;
  a.freckles =
      UniformDouble(rng) < (tone < 0.4f ? 0.35 : 0.08) ? static_cast<float>(UniformDouble(rng, 0.3, 1.0)) : 0.0f;
  a.scalp_hair = UniformDouble(rng) < 0.8;
  a.noise_seed = rng();
  return a;
}

Eigen::Matrix3Xf ProceduralFaceAlbedo(const FaceModel& model, const SkinAppearance& a) {
  GOMBF_CHECK(a.skin.allFinite() && a.skin.minCoeff() >= 0 && a.skin.maxCoeff() <= 1,
              "skin appearance: skin colour outside [0, 1]");
  const Eigen::Matrix3Xf& vertices = model.neutral_vertices;
  auto landmark = [&](int i) -> Eigen::Vector3f { return vertices.col(model.landmark_vertex_ids[i]); };
  auto xy = [](const Eigen::Vector3f& p) { return Eigen::Vector2f(p.x(), p.y()); };
  std::vector<Eigen::Vector2f> outer_lip, brow_right, brow_left;
  for (int i = 48; i < 60; ++i) outer_lip.push_back(xy(landmark(i)));
  for (int i = 17; i < 22; ++i) brow_right.push_back(xy(landmark(i)));  // image-left brow, outer → inner
  for (int i = 26; i > 21; --i) brow_left.push_back(xy(landmark(i)));   // outer → inner
  std::vector<cv::Point2f> lip_polygon;
  for (const auto& p : outer_lip) lip_polygon.emplace_back(p.x(), p.y());
  const float jaw_z = std::min(landmark(0).z(), landmark(16).z());
  const float half_width = 0.5f * std::abs(landmark(16).x() - landmark(0).x());
  const float nose_bottom_y = landmark(33).y(), chin_y = landmark(8).y();
  const float brow_y = 0.5f * (landmark(19).y() + landmark(24).y());
  const float hairline_y = brow_y + 0.45f * (brow_y - nose_bottom_y) + 0.4f;
  const float mouth_z = landmark(51).z(), brow_z = 0.5f * (landmark(19).z() + landmark(24).z());
  const float eye_outer_x = std::abs(landmark(45).x() - landmark(36).x()) * 0.5f;
  const Eigen::Vector2f cheek_right = xy(0.5f * (landmark(31) + landmark(2)) + Eigen::Vector3f(0, 0.8f, 0));
  const Eigen::Vector2f cheek_left = xy(0.5f * (landmark(35) + landmark(14)) + Eigen::Vector3f(0, 0.8f, 0));
  const float face_centre_x = 0.5f * (landmark(0).x() + landmark(16).x());

  Eigen::Matrix3Xf face(3, model.num_vertices());
  const std::vector<FacePartKind> kinds = VertexPartKinds(model);
  const uint64_t seed = a.noise_seed;
#pragma omp parallel for schedule(static)
  for (int v = 0; v < model.num_vertices(); ++v) {
    if (kinds[v] != FacePartKind::kFace) {
      face.col(v) = a.skin;
      continue;
    }
    const Eigen::Vector3f p = vertices.col(v);
    const Eigen::Vector2f q = xy(p);
    const bool front = p.z() > jaw_z - 1.0f;
    // Base tone with low-frequency blotches and fine grain.
    const float blotch = ValueNoise3(p, 0.35f, seed) + 0.5f * ValueNoise3(p, 0.9f, seed + 1);
    Eigen::Vector3f color = a.skin * (1.0f + a.blotchiness * blotch + 0.025f * ValueNoise3(p, 4.0f, seed + 2));
    // Cheek redness: soft blobs on both cheeks (front only).
    if (front && a.cheek_redness > 0) {
      const float d = std::min((q - cheek_right).norm(), (q - cheek_left).norm());
      const float w = a.cheek_redness * std::exp(-d * d / (2.0f * 1.6f * 1.6f));
      color = color.cwiseProduct(Eigen::Vector3f(1.0f + 0.15f * w, 1.0f - 0.25f * w, 1.0f - 0.2f * w));
    }
    // Neck a little darker and less red.
    if (p.y() < chin_y - 1.0f) color *= 0.92f;
    // Freckles: sparse dark spots over nose and cheeks.
    if (front && a.freckles > 0 && p.y() < brow_y && p.y() > nose_bottom_y - 1.5f &&
        std::abs(p.x() - face_centre_x) < eye_outer_x + 1.0f) {
      const float n = ValueNoise3(p, 5.0f, seed + 3);
      const float threshold = 0.75f - 0.3f * a.freckles;
      if (n > threshold) color *= 1.0f - 0.22f * SmoothStep(threshold, threshold + 0.12f, n);
    }
    // Stubble below the nose and over the lower cheeks, chin and upper neck.
    if (a.stubble > 0 && front && p.y() < nose_bottom_y - 0.3f && p.y() > chin_y - 4.5f) {
      const float x_fraction = std::min(1.0f, std::abs(p.x() - face_centre_x) / std::max(half_width, 1e-3f));
      const float top = nose_bottom_y - 0.3f - (1.0f - x_fraction) * 0.0f + x_fraction * 1.2f;
      float w = SmoothStep(top, top - 0.8f, p.y()) *
                SmoothStep(half_width + 0.5f, half_width - 0.5f, std::abs(p.x() - face_centre_x));
      w *= SmoothStep(chin_y - 4.5f, chin_y - 2.5f, p.y());
      const float grain = 0.5f + 0.5f * ValueNoise3(p, 6.0f, seed + 4);
      w *= a.stubble * (0.55f + 0.45f * grain);
      color = Mix(color, a.hair * 0.8f + color * 0.2f, 0.6f * w);
    }
    // Lips: inside the outer lip contour, soft edge, near the mouth's depth.
    if (front && std::abs(p.z() - mouth_z) < 1.5f) {
      const float d = static_cast<float>(cv::pointPolygonTest(lip_polygon, cv::Point2f(q.x(), q.y()), true));
      const float w = SmoothStep(-0.1f, 0.08f, d);
      if (w > 0) color = Mix(color, a.lips * (1.0f + 0.05f * ValueNoise3(p, 3.0f, seed + 5)), w);
    }
    // Brows: a band along each brow polyline, thicker toward the inner end, with hair-like grain.
    if (front && std::abs(p.z() - brow_z) < 2.0f && a.brow_density > 0) {
      for (const auto* brow : {&brow_right, &brow_left}) {
        float along = 0;
        const float d = PolylineDistance(q - Eigen::Vector2f(0, 0.1f), *brow, &along);
        const float half_thickness = 0.18f + 0.22f * along;
        float w = SmoothStep(half_thickness + 0.12f, half_thickness - 0.08f, d);
        if (w <= 0) continue;
        const float grain =
            0.5f + 0.5f * ValueNoise3(Eigen::Vector3f(p.x() * 1.5f, p.y() * 5.0f, p.z()), 2.5f, seed + 6);
        w *= a.brow_density * (0.6f + 0.4f * grain);
        color = Mix(color, a.hair, std::clamp(w, 0.0f, 0.92f));
      }
    }
    // Scalp hair: above the hairline in front, above the ears at the sides and back.
    if (a.scalp_hair) {
      const float edge = 0.6f * ValueNoise3(p, 0.8f, seed + 7);
      const float above_hairline = p.y() - (hairline_y + edge);
      const float behind = (jaw_z - 2.5f) - p.z();
      const float above_ears = p.y() - (landmark(0).y() + 1.2f + edge);
      const float w = std::max(SmoothStep(-0.3f, 0.4f, above_hairline),
                               SmoothStep(-0.3f, 0.6f, behind) * SmoothStep(-0.5f, 0.5f, above_ears));
      if (w > 0) {
        const float grain = 0.75f + 0.25f * ValueNoise3(p, 5.0f, seed + 8);
        color = Mix(color, a.hair * grain, w);
      }
    }
    face.col(v) = color.cwiseMax(0.0f).cwiseMin(1.0f);
  }
  return FaceAlbedo(model, FacePalette{}, face);
}

}  // namespace gombf
