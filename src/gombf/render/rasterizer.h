// gombf's own CPU rasteriser: triangle meshes in the camera frame through a PinholeCamera into an image,
// with a z-buffer, supersampling anti-aliasing, perspective-correct attributes and per-pixel shading.
//
// How it works (and why):
//  1. Setup, per triangle (parallel): project the vertices, cull, snap to an 8-bit sub-sample grid.
//  2. Binning: triangles are listed per horizontal band of sample rows, in mesh order.
//  3. Rasterisation, per band (parallel, OpenMP): integer edge functions stepped incrementally, a
//     top-left-style tie rule so that a sample on an edge shared by two triangles belongs to exactly one,
//     and a z-test on 1/z (nearest wins, ties keep the earlier triangle). Only (1/z, triangle id) are
//     written per sample: the inner loop stays tight.
//  4. Resolve, per pixel row (parallel): the samples of a pixel are grouped by triangle; each group is
//     shaded once at its centroid (perspective-correct barycentrics → albedo, normal, position), weighted
//     by its sample count, and composited over the background by coverage.
// Every sample sees the triangles in mesh order whatever the band split, so results are identical for
// any thread count.
//
// Conventions: pixel (x, y) has its centre at image coordinates (x, y) (OpenCV's, and PinholeCamera's).
// A triangle is front-facing when its vertices appear counter-clockwise seen from the camera in the
// model's right-handed frame (the .gfm convention: counter-clockwise seen from outside).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

#include "gombf/geometry/camera.h"
#include "gombf/render/shading.h"

namespace gombf {

enum class CullMode { kNone, kBack };
enum class Sidedness : uint8_t { kDefault = 0, kTwoSided = 1, kInsideOut = 2 };
// Where lighting is evaluated. Per vertex (then interpolated) is exact enough when triangles are a few
// pixels, as a face model's are, and several times cheaper; per pixel suits large triangles.
enum class ShadingRate { kPerVertex, kPerPixel };

struct RenderOptions {
  int supersampling = 2;  // samples per pixel side: 1 (aliased), 2 (4 samples), 3 (9) or 4 (16)
  CullMode cull = CullMode::kBack;
  ShadingRate shading = ShadingRate::kPerVertex;
  float near_plane_cm = 1.0f;  // triangles with a vertex nearer than this (or behind the camera) are dropped
  int threads = 0;             // 0: OpenMP's default
  // Where the target's colour is not given as a background: linear RGB.
  Eigen::Vector3f background_rgb = Eigen::Vector3f::Zero();
  void Validate() const;
};

// A mesh posed in the camera frame, with per-vertex attributes.
struct RenderMesh {
  Eigen::Matrix3Xf positions_in_cam;  // 3×V, centimetres
  Eigen::Matrix3Xi triangles;         // 3×T vertex ids
  Eigen::Matrix3Xf albedo_rgb;        // 3×V linear RGB in [0, 1]
  Eigen::Matrix3Xf normals_in_cam;    // 3×V unit normals (see ComputeVertexNormals)
  // Optional, one per triangle (empty: every triangle follows RenderOptions::cull):
  //   kDefault    follows RenderOptions::cull;
  //   kTwoSided   never culled, shaded from whichever side is seen (teeth, tongue);
  //   kInsideOut  drawn only from its back, i.e. seen from inside a closed surface (the mouth socket).
  std::vector<Sidedness> sidedness;
  // Optional, one per triangle: 0 = not drawn (render a region of a mesh without copying it).
  std::vector<uint8_t> draw_mask;
  void Validate() const;
};

// Which triangles touch each vertex (CSR): built once per topology, reused for every pose.
struct VertexTriangles {
  std::vector<int> offsets;    // V + 1
  std::vector<int> triangles;  // incident triangles of vertex v: [offsets[v], offsets[v + 1])
  static VertexTriangles Build(const Eigen::Matrix3Xi& triangles, Eigen::Index num_vertices);
};

// Area-weighted vertex normals of a mesh (outward for counter-clockwise triangles), unit length; isolated
// vertices get (0, 0, -1). Deterministic (a gather per vertex in a fixed order) and parallel.
Eigen::Matrix3Xf ComputeVertexNormals(const Eigen::Matrix3Xf& positions, const Eigen::Matrix3Xi& triangles);
void ComputeVertexNormals(const Eigen::Matrix3Xf& positions, const Eigen::Matrix3Xi& triangles,
                          const VertexTriangles& adjacency, Eigen::Matrix3Xf& normals);

// What a render produces, all of the camera's size.
struct RenderTarget {
  cv::Mat color;        // CV_8UC3, BGR, sRGB
  cv::Mat depth_cm;     // CV_32F: camera-frame z of the nearest sample in the pixel; +inf where none
  cv::Mat coverage;     // CV_8U: 255 × the fraction of the pixel's samples that hit a triangle
  cv::Mat triangle_id;  // CV_32S: the triangle seen by most of the pixel's samples; −1 where none

  bool Covered(int x, int y) const { return coverage.at<uint8_t>(y, x) > 0; }
  // The triangle at pixel (x, y), −1 if none or outside the image.
  int TriangleAt(int x, int y) const;
};

namespace detail {
// One triangle after setup (see rasterizer.cc).
struct RasterTriangle {
  bool valid = false;
  bool flip_normal = false;                              // a two-sided triangle seen from its back
  int32_t min_x = 0, max_x = -1, min_y = 0, max_y = -1;  // sample bounding box, inclusive
  int64_t x[3], y[3];          // fixed-point sample coordinates, ordered with positive screen area
  int64_t bias[3];             // 0 or −1: the tie rule for samples exactly on edge k (opposite vertex k)
  float depth_coefficient[3];  // (1/z_k) / area, so that 1/z = Σ E_k · coefficient_k
};
}  // namespace detail

class Rasterizer {
 public:
  explicit Rasterizer(const RenderOptions& options = {});
  const RenderOptions& options() const { return options_; }

  // Draws `mesh` lit by `lighting` into `target`. If target.color is a CV_8UC3 image of the camera's size
  // it is the background the mesh is composited over (anti-aliased edges); otherwise it is created and
  // filled with options().background_rgb. The other buffers are (re)created. Buffers are reused across
  // calls, so one Rasterizer per thread renders many images without allocating.
  void Render(const RenderMesh& mesh, const Lighting& lighting, const PinholeCamera& camera, RenderTarget& target);

 private:
  RenderOptions options_;
  std::vector<detail::RasterTriangle> setups_;
  std::vector<Eigen::Vector3f> screen_;              // per vertex: x, y (pixels), 1/z
  std::vector<int> row_span_min_, row_span_max_;     // per pixel row: columns that may be covered
  std::vector<uint8_t> vertex_use_;                  // per vertex: 1 seen from the front, 2 from the back (bits)
  Eigen::Matrix3Xf front_radiance_, back_radiance_;  // per-vertex shading
  std::vector<std::vector<int>> bins_;
  std::vector<float> sample_inverse_depth_;
  std::vector<int32_t> sample_triangle_;
};

}  // namespace gombf
