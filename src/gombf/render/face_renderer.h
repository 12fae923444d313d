// Rendering a FaceModel: shape for (α, δ), pose (R_cam_from_model, t), vertex normals, per-vertex albedo
// with the model's parts (mouth socket, gums and tongue, teeth, eyeballs) in their own colours, then the
// Rasterizer. One FaceRenderer per thread: it keeps its buffers and the shape of the last identity.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "gombf/geometry/camera.h"
#include "gombf/model/face_model.h"
#include "gombf/render/rasterizer.h"

namespace gombf {

// Linear-RGB colours of the non-skin parts, by ICT part name.
struct FacePalette {
  Eigen::Vector3f skin{0.62f, 0.40f, 0.30f};
  Eigen::Vector3f mouth_socket{0.20f, 0.045f, 0.04f};
  Eigen::Vector3f gums_and_tongue{0.50f, 0.12f, 0.11f};
  Eigen::Vector3f teeth{0.72f, 0.68f, 0.58f};
  Eigen::Vector3f sclera{0.72f, 0.68f, 0.64f};
  Eigen::Vector3f iris{0.10f, 0.055f, 0.025f};
  Eigen::Vector3f pupil{0.01f, 0.01f, 0.01f};
};

enum class FacePartKind { kFace, kMouthSocket, kGumsAndTongue, kTeeth, kEyeball, kOther };
// Classifies an ICT part name ("Face", "Mouth socket", "Eyeball left", ...; case-insensitive).
FacePartKind ClassifyFacePart(const std::string& name);
// The kind of every vertex (vertices outside any part count as kFace).
std::vector<FacePartKind> VertexPartKinds(const FaceModel& model);

// Per-vertex albedo (3×V, linear RGB): `face_albedo` for face vertices (a single skin colour when it is
// empty), palette colours for the other parts; eyeballs get sclera, iris and pupil from their geometry
// (the iris faces the model's +z, the gaze of the neutral eyes).
Eigen::Matrix3Xf FaceAlbedo(const FaceModel& model, const FacePalette& palette = {},
                            const Eigen::Matrix3Xf& face_albedo = {});

// The face area of the model: face-part vertices inside the box of the 68 neutral landmark vertices
// (widened by `margin_cm`, and upward by `forehead_fraction` of the landmarks' height for the forehead),
// in front of the jaw line (ICT's "Face" part is the whole head and neck). 1 = in the area.
std::vector<uint8_t> FaceAreaVertices(const FaceModel& model, double margin_cm = 0.6, double forehead_fraction = 0.45);
// Triangles to draw for the face area: those with every vertex in the area, plus the eyeballs and the
// mouth interior (parts inside the face).
std::vector<uint8_t> FaceAreaTriangles(const FaceModel& model, const std::vector<uint8_t>& area_vertices);

struct FaceRenderRequest {
  Eigen::VectorXf identity;    // α (may be shorter than the model's: the rest are 0)
  Eigen::VectorXf expression;  // δ
  Eigen::Matrix3d R_cam_from_model = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_cm{0.0, 0.0, 60.0};
  const Eigen::Matrix3Xf* albedo = nullptr;             // 3×V linear RGB; nullptr: FaceAlbedo(model)
  const std::vector<uint8_t>* triangle_mask = nullptr;  // per triangle, 0 = not drawn; nullptr: all
};

class FaceRenderer {
 public:
  explicit FaceRenderer(const FaceModel& model, const RenderOptions& options = {});

  // Poses the mesh for the request (shape, camera frame, normals, albedo) without drawing it.
  const RenderMesh& Pose(const FaceRenderRequest& request);
  // Pose + draw. target.color, if it is a CV_8UC3 image of the camera's size, is the background.
  void Render(const FaceRenderRequest& request, const Lighting& lighting, const PinholeCamera& camera,
              RenderTarget& target);

  const FaceModel& model() const { return model_; }
  // The mesh of the last Pose/Render (camera frame).
  const RenderMesh& mesh() const { return mesh_; }
  const Eigen::Matrix3Xf& default_albedo() const { return default_albedo_; }
  const std::vector<FacePartKind>& vertex_parts() const { return vertex_parts_; }

 private:
  const FaceModel& model_;
  Rasterizer rasterizer_;
  RenderMesh mesh_;
  Eigen::Matrix3Xf default_albedo_;
  std::vector<FacePartKind> vertex_parts_;
  VertexTriangles adjacency_;
  Eigen::VectorXf cached_identity_;
  Eigen::VectorXf identity_shape_;  // neutral + B_id·α for cached_identity_, flat 3V
  Eigen::VectorXf shape_;           // + B_exp·δ
};

}  // namespace gombf
