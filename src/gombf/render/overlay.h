// Drawing results on images (cv::Mat, BGR): 68 landmarks, the projected face mesh as a wireframe, and a
// render blended in semi-transparently. Made for per-frame use (label --overlay, tracker videos):
// the wireframe is a decimated copy of the face area, built once, so a 640×480 frame costs a few ms.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

#include "gombf/core/landmarks.h"
#include "gombf/geometry/camera.h"
#include "gombf/model/face_model.h"
#include "gombf/render/rasterizer.h"

namespace gombf {

struct LandmarkStyle {
  cv::Scalar color{0, 255, 0};  // BGR
  double radius_px = 2.0;
  bool draw_indices = false;  // 1-based iBUG numbers beside the dots
  double font_scale = 0.3;
  cv::Scalar index_color{255, 255, 255};
};

// Anti-aliased filled dots (sub-pixel centres) at the 68 landmarks; non-finite points are skipped.
void DrawLandmarks(cv::Mat& image, const Landmarks2D& landmarks_px, const LandmarkStyle& style = {});

struct WireframeStyle {
  cv::Scalar color{255, 200, 0};  // BGR
  int thickness = 1;
  bool antialiased = true;
  // Edges whose both neighbouring triangles face away from the camera are left out.
  bool cull_back_faces = true;
  // Optional depth test against a render of the same pose and camera: an edge is drawn only where its
  // midpoint is not behind the rendered surface (by more than depth_tolerance_cm).
  const RenderTarget* depth = nullptr;
  float depth_tolerance_cm = 0.3f;
};

// A decimated wireframe of the model's face area: vertices clustered by geodesic distance along the
// mesh (so the lips stay apart when the mouth opens), each cluster represented by one model vertex that
// moves with the full model. Built once per model; drawing projects only the representatives.
class FaceWireframe {
 public:
  FaceWireframe() = default;
  // The face area is the box of the 68 neutral landmark vertices (plus a margin and the forehead), front
  // of the head only. `spacing_cm`: cluster radius along the surface.
  static FaceWireframe Build(const FaceModel& model, double spacing_cm = 0.7);

  // Model vertex id of each wireframe vertex.
  const std::vector<int>& vertex_ids() const { return vertex_ids_; }
  // Triangles over wireframe vertices (counter-clockwise from outside, like the model's).
  const Eigen::Matrix3Xi& triangles() const { return triangles_; }
  // Unique edges (wireframe vertex pairs) and, for each, up to two adjacent triangles (−1 for none).
  const std::vector<std::array<int, 2>>& edges() const { return edges_; }
  const std::vector<std::array<int, 2>>& edge_triangles() const { return edge_triangles_; }

  // Draws the wireframe for a posed mesh: `vertices_in_cam` are all model vertices in the camera frame.
  void Draw(cv::Mat& image, const Eigen::Matrix3Xf& vertices_in_cam, const PinholeCamera& camera,
            const WireframeStyle& style = {}) const;

 private:
  std::vector<int> vertex_ids_;
  Eigen::Matrix3Xi triangles_;
  std::vector<std::array<int, 2>> edges_;
  std::vector<std::array<int, 2>> edge_triangles_;
};

// Blends a render into `image` (same size): image ← image + opacity·coverage·(render − image).
void BlendRender(cv::Mat& image, const RenderTarget& render, double opacity = 0.5);

// Tiles images (BGR or gray, any sizes) into one sheet of `columns` columns, each scaled to fit a
// cell_width×cell_height cell, with an optional caption under each.
cv::Mat ContactSheet(const std::vector<cv::Mat>& images, const std::vector<std::string>& captions, int columns,
                     int cell_width, int cell_height);

}  // namespace gombf
