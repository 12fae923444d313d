#include "gombf/render/face_renderer.h"

#include <omp.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "gombf/core/error.h"
#include "gombf/core/thread_count.h"
#include "gombf/geometry/rotation.h"

namespace gombf {

namespace {

std::string Lowercase(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

// Rows of the flat 3V shape are split in chunks of this many for the parallel shape evaluation.
constexpr Eigen::Index kShapeChunk = 8192;

}  // namespace

FacePartKind ClassifyFacePart(const std::string& name) {
  const std::string lower = Lowercase(name);
  if (lower.find("mouth") != std::string::npos) return FacePartKind::kMouthSocket;
  if (lower.find("gum") != std::string::npos || lower.find("tongue") != std::string::npos)
    return FacePartKind::kGumsAndTongue;
  if (lower.find("teeth") != std::string::npos || lower.find("tooth") != std::string::npos) return FacePartKind::kTeeth;
  if (lower.find("eyeball") != std::string::npos) return FacePartKind::kEyeball;
  if (lower == "face" || lower.find("face") != std::string::npos) return FacePartKind::kFace;
  return FacePartKind::kOther;
}

std::vector<FacePartKind> VertexPartKinds(const FaceModel& model) {
  std::vector<FacePartKind> kinds(model.num_vertices(), FacePartKind::kFace);
  for (const MeshPart& part : model.parts) {
    const FacePartKind kind = ClassifyFacePart(part.name);
    for (int v = part.first_vertex; v < part.first_vertex + part.vertex_count && v < model.num_vertices(); ++v)
      kinds[v] = kind;
  }
  return kinds;
}

Eigen::Matrix3Xf FaceAlbedo(const FaceModel& model, const FacePalette& palette, const Eigen::Matrix3Xf& face_albedo) {
  const int V = model.num_vertices();
  GOMBF_CHECK(face_albedo.cols() == 0 || face_albedo.cols() == V, "face albedo: {} colours for {} vertices",
              face_albedo.cols(), V);
  Eigen::Matrix3Xf albedo(3, V);
  const std::vector<FacePartKind> kinds = VertexPartKinds(model);
  for (int v = 0; v < V; ++v) {
    switch (kinds[v]) {
      case FacePartKind::kMouthSocket: albedo.col(v) = palette.mouth_socket; break;
      case FacePartKind::kGumsAndTongue: albedo.col(v) = palette.gums_and_tongue; break;
      case FacePartKind::kTeeth: albedo.col(v) = palette.teeth; break;
      case FacePartKind::kEyeball: albedo.col(v) = palette.sclera; break;
      default: albedo.col(v) = face_albedo.cols() ? Eigen::Vector3f(face_albedo.col(v)) : palette.skin;
    }
  }
  // Iris and pupil: around each eyeball's forward axis (+z of the model), by angle from its centre.
  for (const MeshPart& part : model.parts) {
    if (ClassifyFacePart(part.name) != FacePartKind::kEyeball || part.vertex_count == 0) continue;
    const auto vertices = model.neutral_vertices.middleCols(part.first_vertex, part.vertex_count);
    const Eigen::Vector3f centre = vertices.rowwise().mean();
    for (int i = 0; i < part.vertex_count; ++i) {
      const Eigen::Vector3f direction = (vertices.col(i) - centre).normalized();
      const float cosine = direction.z();
      Eigen::Vector3f color = palette.sclera;
      if (cosine > std::cos(Radians(13.0)))
        color = palette.pupil;
      else if (cosine > std::cos(Radians(30.0)))
        color = palette.iris;
      else if (cosine > std::cos(Radians(33.0)))
        color = 0.5f * (palette.iris + palette.sclera);  // limbus
      albedo.col(part.first_vertex + i) = color;
    }
  }
  return albedo;
}

std::vector<uint8_t> FaceAreaVertices(const FaceModel& model, double margin_cm, double forehead_fraction) {
  const std::vector<FacePartKind> kinds = VertexPartKinds(model);
  Eigen::Vector3f low = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity()), high = -low;
  for (const int v : model.landmark_vertex_ids) {
    low = low.cwiseMin(model.neutral_vertices.col(v));
    high = high.cwiseMax(model.neutral_vertices.col(v));
  }
  const float margin = static_cast<float>(margin_cm);
  const float forehead = static_cast<float>(forehead_fraction) * (high.y() - low.y());
  std::vector<uint8_t> area(model.num_vertices(), 0);
  for (int v = 0; v < model.num_vertices(); ++v) {
    const Eigen::Vector3f p = model.neutral_vertices.col(v);
    area[v] = kinds[v] == FacePartKind::kFace && p.x() >= low.x() - margin && p.x() <= high.x() + margin &&
              p.y() >= low.y() - margin && p.y() <= high.y() + forehead && p.z() >= low.z() - margin;
  }
  return area;
}

std::vector<uint8_t> FaceAreaTriangles(const FaceModel& model, const std::vector<uint8_t>& area_vertices) {
  GOMBF_CHECK(static_cast<int>(area_vertices.size()) == model.num_vertices(), "face area: {} flags for {} vertices",
              area_vertices.size(), model.num_vertices());
  const std::vector<FacePartKind> kinds = VertexPartKinds(model);
  std::vector<uint8_t> triangles(model.num_triangles(), 0);
  for (int t = 0; t < model.num_triangles(); ++t) {
    const int a = model.triangles(0, t), b = model.triangles(1, t), c = model.triangles(2, t);
    triangles[t] = kinds[a] == FacePartKind::kFace ? (area_vertices[a] && area_vertices[b] && area_vertices[c])
                                                   : kinds[a] != FacePartKind::kOther;
  }
  return triangles;
}

FaceRenderer::FaceRenderer(const FaceModel& model, const RenderOptions& options) : model_(model), rasterizer_(options) {
  GOMBF_CHECK(model.num_vertices() > 0 && model.num_triangles() > 0, "face renderer: the model has no mesh");
  default_albedo_ = FaceAlbedo(model);
  vertex_parts_ = VertexPartKinds(model);
  mesh_.triangles = model.triangles;
  adjacency_ = VertexTriangles::Build(model.triangles, model.num_vertices());
  // Every ICT part, the mouth socket included, is wound counter-clockwise toward where it is seen from
  // (the socket's inside faces inward), so ordinary back-face culling is right for all of them: no
  // per-triangle sidedness is needed.
}

const RenderMesh& FaceRenderer::Pose(const FaceRenderRequest& request) {
  const Eigen::Index V = model_.num_vertices(), rows = 3 * V;
  GOMBF_CHECK(request.identity.size() <= model_.num_identities(),
              "face renderer: {} identity coefficients, model has {}", request.identity.size(),
              model_.num_identities());
  GOMBF_CHECK(request.expression.size() <= model_.num_expressions(),
              "face renderer: {} expression weights, model has {}", request.expression.size(),
              model_.num_expressions());
  GOMBF_CHECK(request.identity.allFinite() && request.expression.allFinite() && request.R_cam_from_model.allFinite() &&
                  request.translation_cm.allFinite(),
              "face renderer: non-finite coefficients or pose");
  GOMBF_CHECK(!request.albedo || request.albedo->cols() == V, "face renderer: {} albedo colours for {} vertices",
              request.albedo ? request.albedo->cols() : 0, V);
  const Eigen::Map<const Eigen::VectorXf> neutral(model_.neutral_vertices.data(), rows);
  const Eigen::Index chunks = (rows + kShapeChunk - 1) / kShapeChunk;
  const int threads = ResolveThreadCount(rasterizer_.options().threads);
  // The identity part changes rarely (once per person): keep it.
  if (identity_shape_.size() != rows || cached_identity_.size() != request.identity.size() ||
      cached_identity_ != request.identity) {
    identity_shape_.resize(rows);
    const Eigen::Index n = request.identity.size();
#pragma omp parallel for schedule(static) num_threads(threads)
    for (Eigen::Index c = 0; c < chunks; ++c) {
      const Eigen::Index r0 = c * kShapeChunk, count = std::min(kShapeChunk, rows - r0);
      auto out = identity_shape_.segment(r0, count);
      out = neutral.segment(r0, count);
      if (n > 0) out.noalias() += model_.identity_basis.block(r0, 0, count, n) * request.identity;
    }
    cached_identity_ = request.identity;
  }
  // Expressions are sparse in practice: only the active blendshapes are read.
  std::vector<int> active;
  for (Eigen::Index j = 0; j < request.expression.size(); ++j)
    if (request.expression[j] != 0.0f) active.push_back(static_cast<int>(j));
  shape_.resize(rows);
  const Eigen::Matrix3f R = request.R_cam_from_model.cast<float>();
  const Eigen::Vector3f t = request.translation_cm.cast<float>();
  mesh_.positions_in_cam.resize(3, V);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (Eigen::Index c = 0; c < chunks; ++c) {
    const Eigen::Index r0 = c * kShapeChunk, count = std::min(kShapeChunk, rows - r0);
    auto out = shape_.segment(r0, count);
    out = identity_shape_.segment(r0, count);
    for (const int j : active) out += request.expression[j] * model_.expression_basis.col(j).segment(r0, count);
  }
  const Eigen::Map<const Eigen::Matrix3Xf> vertices(shape_.data(), 3, V);
  mesh_.positions_in_cam.noalias() = R * vertices;
  mesh_.positions_in_cam.colwise() += t;
  ComputeVertexNormals(mesh_.positions_in_cam, mesh_.triangles, adjacency_, mesh_.normals_in_cam);
  mesh_.albedo_rgb = request.albedo ? *request.albedo : default_albedo_;
  GOMBF_CHECK(!request.triangle_mask || static_cast<int>(request.triangle_mask->size()) == model_.num_triangles(),
              "face renderer: {} triangle-mask flags for {} triangles",
              request.triangle_mask ? request.triangle_mask->size() : 0, model_.num_triangles());
  if (request.triangle_mask)
    mesh_.draw_mask = *request.triangle_mask;
  else
    mesh_.draw_mask.clear();
  return mesh_;
}

void FaceRenderer::Render(const FaceRenderRequest& request, const Lighting& lighting, const PinholeCamera& camera,
                          RenderTarget& target) {
  Pose(request);
  rasterizer_.Render(mesh_, lighting, camera, target);
}

}  // namespace gombf
