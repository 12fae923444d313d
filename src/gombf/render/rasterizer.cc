#include "gombf/render/rasterizer.h"

#include <Eigen/Geometry>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "gombf/core/error.h"
#include "gombf/core/thread_count.h"

namespace gombf {

namespace {

constexpr int kSubBits = 8;  // vertex positions snap to 1/256 of a sample
constexpr int64_t kSubOne = int64_t{1} << kSubBits;
constexpr int kBandRows = 16;  // sample rows per bin
// Projected vertices farther than this from the image (in samples) would overflow the 64-bit edge
// functions; triangles with such a vertex are dropped (they can only arise within a few cm of the camera).
constexpr double kGuardBandSamples = double(1 << 21);

int64_t CeilShift(int64_t value) { return -((-value) >> kSubBits); }  // ceil(value / 256)
int64_t FloorShift(int64_t value) { return value >> kSubBits; }       // floor(value / 256)

}  // namespace

void RenderOptions::Validate() const {
  GOMBF_CHECK(supersampling >= 1 && supersampling <= 4, "render options: supersampling {} must be 1, 2, 3 or 4",
              supersampling);
  GOMBF_CHECK(std::isfinite(near_plane_cm) && near_plane_cm > 0, "render options: near plane {} cm must be positive",
              near_plane_cm);
  GOMBF_CHECK(threads >= 0, "render options: threads {} must be >= 0", threads);
  GOMBF_CHECK(background_rgb.allFinite() && background_rgb.minCoeff() >= 0 && background_rgb.maxCoeff() <= 1,
              "render options: background colour must lie in [0, 1]");
}

void RenderMesh::Validate() const {
  const Eigen::Index V = positions_in_cam.cols();
  GOMBF_CHECK(albedo_rgb.cols() == V, "render mesh: {} albedo colours for {} vertices", albedo_rgb.cols(), V);
  GOMBF_CHECK(normals_in_cam.cols() == V, "render mesh: {} normals for {} vertices", normals_in_cam.cols(), V);
  GOMBF_CHECK(triangles.size() == 0 || (triangles.minCoeff() >= 0 && triangles.maxCoeff() < V),
              "render mesh: triangle vertex id out of range [0, {})", V);
  GOMBF_CHECK(sidedness.empty() || static_cast<Eigen::Index>(sidedness.size()) == triangles.cols(),
              "render mesh: {} sidedness flags for {} triangles", sidedness.size(), triangles.cols());
  GOMBF_CHECK(draw_mask.empty() || static_cast<Eigen::Index>(draw_mask.size()) == triangles.cols(),
              "render mesh: {} draw-mask flags for {} triangles", draw_mask.size(), triangles.cols());
  GOMBF_CHECK(positions_in_cam.allFinite(), "render mesh: non-finite vertex positions");
}

VertexTriangles VertexTriangles::Build(const Eigen::Matrix3Xi& triangles, Eigen::Index num_vertices) {
  VertexTriangles adjacency;
  adjacency.offsets.assign(num_vertices + 1, 0);
  for (Eigen::Index t = 0; t < triangles.cols(); ++t)
    for (int k = 0; k < 3; ++k) ++adjacency.offsets[triangles(k, t) + 1];
  for (Eigen::Index v = 0; v < num_vertices; ++v) adjacency.offsets[v + 1] += adjacency.offsets[v];
  adjacency.triangles.resize(adjacency.offsets[num_vertices]);
  std::vector<int> fill(adjacency.offsets.begin(), adjacency.offsets.end() - 1);
  for (Eigen::Index t = 0; t < triangles.cols(); ++t)
    for (int k = 0; k < 3; ++k) adjacency.triangles[fill[triangles(k, t)]++] = static_cast<int>(t);
  return adjacency;
}

void ComputeVertexNormals(const Eigen::Matrix3Xf& positions, const Eigen::Matrix3Xi& triangles,
                          const VertexTriangles& adjacency, Eigen::Matrix3Xf& normals) {
  const Eigen::Index V = positions.cols(), T = triangles.cols();
  GOMBF_CHECK(static_cast<Eigen::Index>(adjacency.offsets.size()) == V + 1,
              "vertex normals: adjacency for {} vertices, mesh has {}", adjacency.offsets.size() - 1, V);
  // Face normals of length 2·area, so that their sum is area-weighted.
  Eigen::Matrix3Xf face_normals(3, T);
#pragma omp parallel for schedule(static)
  for (Eigen::Index t = 0; t < T; ++t) {
    const Eigen::Vector3f a = positions.col(triangles(0, t));
    face_normals.col(t) = (positions.col(triangles(1, t)) - a).cross(positions.col(triangles(2, t)) - a);
  }
  normals.resize(3, V);
#pragma omp parallel for schedule(static)
  for (Eigen::Index v = 0; v < V; ++v) {
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (int i = adjacency.offsets[v]; i < adjacency.offsets[v + 1]; ++i)
      sum += face_normals.col(adjacency.triangles[i]);
    const float norm = sum.norm();
    normals.col(v) = norm > 0 ? Eigen::Vector3f(sum / norm) : Eigen::Vector3f(0, 0, -1);
  }
}

Eigen::Matrix3Xf ComputeVertexNormals(const Eigen::Matrix3Xf& positions, const Eigen::Matrix3Xi& triangles) {
  Eigen::Matrix3Xf normals;
  ComputeVertexNormals(positions, triangles, VertexTriangles::Build(triangles, positions.cols()), normals);
  return normals;
}

int RenderTarget::TriangleAt(int x, int y) const {
  if (triangle_id.empty() || x < 0 || y < 0 || x >= triangle_id.cols || y >= triangle_id.rows) return -1;
  return triangle_id.at<int32_t>(y, x);
}

Rasterizer::Rasterizer(const RenderOptions& options) : options_(options) { options_.Validate(); }

void Rasterizer::Render(const RenderMesh& mesh, const Lighting& given_lighting, const PinholeCamera& camera,
                        RenderTarget& target) {
  mesh.Validate();
  Lighting lighting = given_lighting;
  lighting.Prepare();
  camera.Validate();
  const int S = options_.supersampling;
  const int W = camera.width, H = camera.height;
  const int Ws = W * S, Hs = H * S;
  const int threads = ResolveThreadCount(options_.threads);
  const Eigen::Index V = mesh.positions_in_cam.cols();
  const Eigen::Index T = mesh.triangles.cols();
  const float f = static_cast<float>(camera.focal_length_px);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);

  // 1. Vertices to the screen (pixels) and 1/z.
  screen_.resize(V);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (Eigen::Index v = 0; v < V; ++v) {
    const Eigen::Vector3f p = mesh.positions_in_cam.col(v);
    const float inverse_z = 1.0f / p.z();
    screen_[v] = {f * p.x() * inverse_z + cx, f * p.y() * inverse_z + cy, inverse_z};
  }

  // 2. Triangle setup.
  setups_.resize(T);
  const float near = options_.near_plane_cm;
  const bool cull = options_.cull == CullMode::kBack;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (Eigen::Index t = 0; t < T; ++t) {
    detail::RasterTriangle& s = setups_[t];
    s.valid = false;
    if (!mesh.draw_mask.empty() && !mesh.draw_mask[t]) continue;
    int ids[3] = {mesh.triangles(0, t), mesh.triangles(1, t), mesh.triangles(2, t)};
    bool usable = true;
    for (int k = 0; k < 3; ++k) {
      if (!(mesh.positions_in_cam(2, ids[k]) >= near)) usable = false;
      const double sx = (double(screen_[ids[k]].x()) + 0.5) * S - 0.5;
      const double sy = (double(screen_[ids[k]].y()) + 0.5) * S - 0.5;
      if (!(std::abs(sx) < kGuardBandSamples && std::abs(sy) < kGuardBandSamples)) usable = false;
      if (usable) {  // round half away from zero (inline, unlike llround's libm call)
        const double fx = sx * kSubOne, fy = sy * kSubOne;
        s.x[k] = static_cast<int64_t>(fx >= 0 ? fx + 0.5 : fx - 0.5);
        s.y[k] = static_cast<int64_t>(fy >= 0 ? fy + 0.5 : fy - 0.5);
      }
    }
    if (!usable) continue;
    int64_t area = (s.x[1] - s.x[0]) * (s.y[2] - s.y[0]) - (s.y[1] - s.y[0]) * (s.x[2] - s.x[0]);
    if (area == 0) continue;
    // With y pointing down, a negative area here is counter-clockwise as seen by the camera: front-facing.
    const bool back_facing = area > 0;
    const Sidedness side = mesh.sidedness.empty() ? Sidedness::kDefault : mesh.sidedness[t];
    if (side == Sidedness::kInsideOut ? !back_facing : (back_facing && cull && side != Sidedness::kTwoSided)) continue;
    if (!back_facing) {  // make the screen order positive
      std::swap(s.x[1], s.x[2]);
      std::swap(s.y[1], s.y[2]);
      std::swap(ids[1], ids[2]);
      area = -area;
    }
    s.flip_normal = back_facing;
    const int64_t min_x = CeilShift(std::min({s.x[0], s.x[1], s.x[2]}));
    const int64_t max_x = FloorShift(std::max({s.x[0], s.x[1], s.x[2]}));
    const int64_t min_y = CeilShift(std::min({s.y[0], s.y[1], s.y[2]}));
    const int64_t max_y = FloorShift(std::max({s.y[0], s.y[1], s.y[2]}));
    s.min_x = static_cast<int32_t>(std::max<int64_t>(min_x, 0));
    s.max_x = static_cast<int32_t>(std::min<int64_t>(max_x, Ws - 1));
    s.min_y = static_cast<int32_t>(std::max<int64_t>(min_y, 0));
    s.max_y = static_cast<int32_t>(std::min<int64_t>(max_y, Hs - 1));
    if (s.min_x > s.max_x || s.min_y > s.max_y) continue;
    for (int k = 0; k < 3; ++k) {
      // Edge k runs from vertex k+1 to vertex k+2. A sample exactly on it is inside only for one of the
      // two directions an edge can be traversed in, so shared edges are drawn exactly once.
      const int a = (k + 1) % 3, b = (k + 2) % 3;
      const int64_t dx = s.x[b] - s.x[a], dy = s.y[b] - s.y[a];
      s.bias[k] = (dy > 0 || (dy == 0 && dx < 0)) ? 0 : -1;
      s.depth_coefficient[k] = static_cast<float>(double(screen_[ids[k]].z()) / double(area));
    }
    s.valid = true;
  }

  // 3. Bins of sample rows, triangles in mesh order.
  const int num_bands = (Hs + kBandRows - 1) / kBandRows;
  bins_.resize(num_bands);
  for (auto& bin : bins_) bin.clear();
  // Also the span of pixel columns each pixel row can be covered in (from the bounding boxes): the
  // resolve only looks at samples inside it.
  row_span_min_.assign(H, W);
  row_span_max_.assign(H, -1);
  for (Eigen::Index t = 0; t < T; ++t) {
    const detail::RasterTriangle& s = setups_[t];
    if (!s.valid) continue;
    for (int band = s.min_y / kBandRows; band <= s.max_y / kBandRows; ++band)
      bins_[band].push_back(static_cast<int>(t));
    const int x0 = s.min_x / S, x1 = s.max_x / S;
    for (int y = s.min_y / S; y <= s.max_y / S; ++y) {
      row_span_min_[y] = std::min(row_span_min_[y], x0);
      row_span_max_[y] = std::max(row_span_max_[y], x1);
    }
  }

  // 4. Rasterise: 1/z and triangle id per sample.
  sample_inverse_depth_.assign(size_t(Ws) * Hs, 0.0f);
  sample_triangle_.assign(size_t(Ws) * Hs, -1);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int band = 0; band < num_bands; ++band) {
    const int band_y0 = band * kBandRows, band_y1 = std::min(Hs - 1, band_y0 + kBandRows - 1);
    for (const int t : bins_[band]) {
      const detail::RasterTriangle& s = setups_[t];
      const int y0 = std::max(s.min_y, band_y0), y1 = std::min(s.max_y, band_y1);
      // Edge k: E_k(P) = (x_b − x_a)(P_y − y_a) − (y_b − y_a)(P_x − x_a), stepped per sample.
      int64_t step_x[3], step_y[3], row_start[3];
      const int64_t px0 = int64_t{s.min_x} << kSubBits, py0 = int64_t{y0} << kSubBits;
      for (int k = 0; k < 3; ++k) {
        const int a = (k + 1) % 3, b = (k + 2) % 3;
        const int64_t dx = s.x[b] - s.x[a], dy = s.y[b] - s.y[a];
        step_x[k] = -dy << kSubBits;
        step_y[k] = dx << kSubBits;
        row_start[k] = dx * (py0 - s.y[a]) - dy * (px0 - s.x[a]) + s.bias[k];
      }
      const float c0 = s.depth_coefficient[0], c1 = s.depth_coefficient[1], c2 = s.depth_coefficient[2];
      // 1/z is affine in the sample position: start each row exactly, then step (the same arithmetic
      // whichever band the row falls in, so results do not depend on the split).
      const float depth_step = float(step_x[0]) * c0 + float(step_x[1]) * c1 + float(step_x[2]) * c2;
      for (int y = y0; y <= y1; ++y) {
        int64_t e0 = row_start[0], e1 = row_start[1], e2 = row_start[2];
        float inverse_z = float(e0) * c0 + float(e1) * c1 + float(e2) * c2;
        float* depth_row = sample_inverse_depth_.data() + size_t(y) * Ws;
        int32_t* id_row = sample_triangle_.data() + size_t(y) * Ws;
        for (int x = s.min_x; x <= s.max_x; ++x) {
          // The bias (0 or −1) in e only decides ties; it is far too small to matter for the depth.
          if ((e0 | e1 | e2) >= 0 && inverse_z > depth_row[x]) {
            depth_row[x] = inverse_z;
            id_row[x] = t;
          }
          e0 += step_x[0];
          e1 += step_x[1];
          e2 += step_x[2];
          inverse_z += depth_step;
        }
        row_start[0] += step_y[0];
        row_start[1] += step_y[1];
        row_start[2] += step_y[2];
      }
    }
  }

  // 5. Per-vertex shading (ShadingRate::kPerVertex): only vertices of drawn triangles, from the side
  // they are seen from.
  const bool per_vertex = options_.shading == ShadingRate::kPerVertex;
  if (per_vertex) {
    vertex_use_.assign(V, 0);
    for (Eigen::Index t = 0; t < T; ++t) {
      const detail::RasterTriangle& s = setups_[t];
      if (!s.valid) continue;
      const uint8_t bit = s.flip_normal ? 2 : 1;
      for (int k = 0; k < 3; ++k) vertex_use_[mesh.triangles(k, t)] |= bit;
    }
    front_radiance_.resize(3, V);
    back_radiance_.resize(3, V);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (Eigen::Index v = 0; v < V; ++v) {
      if (!vertex_use_[v]) continue;
      const Eigen::Vector3f to_viewer = -mesh.positions_in_cam.col(v).normalized();
      const Eigen::Vector3f normal = mesh.normals_in_cam.col(v);
      if (vertex_use_[v] & 1) front_radiance_.col(v) = lighting.Shade(mesh.albedo_rgb.col(v), normal, to_viewer);
      if (vertex_use_[v] & 2) back_radiance_.col(v) = lighting.Shade(mesh.albedo_rgb.col(v), -normal, to_viewer);
    }
  }

  // 6. Resolve: shade each triangle once per pixel, composite over the background.
  const bool have_background = target.color.type() == CV_8UC3 && target.color.cols == W && target.color.rows == H;
  if (!have_background) {
    const cv::Vec3b bg(SrgbByteFromLinear(options_.background_rgb.z()), SrgbByteFromLinear(options_.background_rgb.y()),
                       SrgbByteFromLinear(options_.background_rgb.x()));
    target.color.create(H, W, CV_8UC3);
    target.color.setTo(cv::Scalar(bg[0], bg[1], bg[2]));
  }
  target.depth_cm.create(H, W, CV_32F);
  target.coverage.create(H, W, CV_8U);
  target.triangle_id.create(H, W, CV_32S);
  const int samples_per_pixel = S * S;
  const float inverse_samples = 1.0f / samples_per_pixel;
  float sample_offset[4];  // sample centres within the pixel, pixel units from its centre
  for (int a = 0; a < S; ++a) sample_offset[a] = (a + 0.5f) / S - 0.5f;
  // Raw pointers held in locals: the byte stores below may alias anything, which would otherwise make
  // the compiler reload every member and Eigen data pointer after each store.
  const int32_t* const sample_ids = sample_triangle_.data();
  const float* const sample_depths = sample_inverse_depth_.data();
  const Eigen::Vector3f* const screen = screen_.data();
  const detail::RasterTriangle* const setups = setups_.data();
  const int* const triangle_vertices = mesh.triangles.data();
  const float* const front = front_radiance_.data();
  const float* const back = back_radiance_.data();
#pragma omp parallel for schedule(dynamic, 4) num_threads(threads)
  for (int y = 0; y < H; ++y) {
    auto* color_row = target.color.ptr<cv::Vec3b>(y);
    auto* depth_row = target.depth_cm.ptr<float>(y);
    auto* coverage_row = target.coverage.ptr<uint8_t>(y);
    auto* id_row = target.triangle_id.ptr<int32_t>(y);
    // Outside the row's span nothing was drawn.
    const int span_min = row_span_min_[y], span_max = row_span_max_[y];
    for (int x = 0; x < W; ++x) {
      if (x < span_min || x > span_max) {
        coverage_row[x] = 0;
        depth_row[x] = std::numeric_limits<float>::infinity();
        id_row[x] = -1;
      }
    }
    for (int x = span_min; x <= span_max; ++x) {
      // Group the pixel's samples by triangle (at most 16 groups).
      int group_id[16], group_count[16];
      float group_sx[16], group_sy[16];
      int groups = 0, covered = 0;
      float max_inverse_depth = 0.0f;
      for (int b = 0; b < S; ++b) {
        const size_t row = size_t(y * S + b) * Ws;
        for (int a = 0; a < S; ++a) {
          const size_t index = row + size_t(x * S + a);
          const int32_t t = sample_ids[index];
          if (t < 0) continue;
          ++covered;
          max_inverse_depth = std::max(max_inverse_depth, sample_depths[index]);
          int g = 0;
          while (g < groups && group_id[g] != t) ++g;
          if (g == groups) {
            group_id[g] = t;
            group_count[g] = 0;
            group_sx[g] = group_sy[g] = 0.0f;
            ++groups;
          }
          ++group_count[g];
          group_sx[g] += sample_offset[a];
          group_sy[g] += sample_offset[b];
        }
      }
      coverage_row[x] = static_cast<uint8_t>((covered * 255 + samples_per_pixel / 2) / samples_per_pixel);
      if (covered == 0) {
        depth_row[x] = std::numeric_limits<float>::infinity();
        id_row[x] = -1;
        continue;
      }
      depth_row[x] = 1.0f / max_inverse_depth;
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      int best = 0;
      for (int g = 0; g < groups; ++g) {
        if (group_count[g] > group_count[best]) best = g;
        const int t = group_id[g];
        const float px = x + group_sx[g] / group_count[g], py = y + group_sy[g] / group_count[g];
        const int i0 = triangle_vertices[3 * t], i1 = triangle_vertices[3 * t + 1], i2 = triangle_vertices[3 * t + 2];
        const Eigen::Vector3f s0 = screen[i0], s1 = screen[i1], s2 = screen[i2];
        // Screen-space barycentrics at the group's centroid, then perspective correction with 1/z.
        const float e1x = s1.x() - s0.x(), e1y = s1.y() - s0.y(), e2x = s2.x() - s0.x(), e2y = s2.y() - s0.y();
        const float det = e1x * e2y - e2x * e1y;
        const float qx = px - s0.x(), qy = py - s0.y();
        float l1 = (qx * e2y - e2x * qy) / det, l2 = (e1x * qy - qx * e1y) / det;
        float l0 = 1.0f - l1 - l2;
        l0 = std::max(l0, 0.0f) * s0.z();
        l1 = std::max(l1, 0.0f) * s1.z();
        l2 = std::max(l2, 0.0f) * s2.z();
        const float inverse_total = 1.0f / (l0 + l1 + l2);
        const float w0 = l0 * inverse_total, w1 = l1 * inverse_total, w2 = 1.0f - w0 - w1;
        if (per_vertex) {
          const float* radiance = setups[t].flip_normal ? back : front;
          const float* r0 = radiance + 3 * i0;
          const float* r1 = radiance + 3 * i1;
          const float* r2 = radiance + 3 * i2;
          const float weight = float(group_count[g]);
          for (int c = 0; c < 3; ++c) sum[c] += weight * (w0 * r0[c] + w1 * r1[c] + w2 * r2[c]);
          continue;
        }
        const Eigen::Vector3f albedo =
            w0 * mesh.albedo_rgb.col(i0) + w1 * mesh.albedo_rgb.col(i1) + w2 * mesh.albedo_rgb.col(i2);
        Eigen::Vector3f normal =
            w0 * mesh.normals_in_cam.col(i0) + w1 * mesh.normals_in_cam.col(i1) + w2 * mesh.normals_in_cam.col(i2);
        const float normal_length = normal.norm();
        normal = normal_length > 0 ? Eigen::Vector3f(normal / normal_length) : Eigen::Vector3f(0, 0, -1);
        if (setups[t].flip_normal) normal = -normal;
        const Eigen::Vector3f position = w0 * mesh.positions_in_cam.col(i0) + w1 * mesh.positions_in_cam.col(i1) +
                                         w2 * mesh.positions_in_cam.col(i2);
        const Eigen::Vector3f to_viewer = -position.normalized();
        sum += float(group_count[g]) * lighting.Shade(albedo, normal, to_viewer);
      }
      id_row[x] = group_id[best];
      const Eigen::Vector3f face = sum / float(covered);
      const float weight = covered * inverse_samples;
      cv::Vec3b& out = color_row[x];
      const float face_bgr[3] = {float(SrgbByteFromLinear(face.z())), float(SrgbByteFromLinear(face.y())),
                                 float(SrgbByteFromLinear(face.x()))};
      for (int c = 0; c < 3; ++c) out[c] = static_cast<uint8_t>(weight * face_bgr[c] + (1.0f - weight) * out[c] + 0.5f);
    }
  }
}

}  // namespace gombf
