// The parametric face (paper Eq. 1): S = neutral + B_id·α + B_exp·δ, in model-frame centimetres.
// Built from the ICT-FaceKit light model by ict_import.h, stored as a .gfm file by model_file.h.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "gombf/core/landmarks.h"

namespace gombf {

// A named group of vertices of the source mesh (ICT's "geometries": face, mouth socket, teeth, …).
struct MeshPart {
  std::string name;
  int first_vertex = 0;  // in this model's (kept) vertex numbering
  int vertex_count = 0;
};

// For one jaw-line landmark: candidate vertices across the cheek, ordered from the frontal jaw
// vertex inward toward the face's vertical midline. The silhouette vertex for a pose is chosen among
// them (see contour.h).
struct ContourLine {
  int landmark = 0;             // 0..16 (iBUG jaw points)
  std::vector<int> vertex_ids;  // candidates; vertex_ids[0] is the frontal landmark vertex
};

struct FaceModel {
  // Geometry, 3×V, model frame, centimetres.
  Eigen::Matrix3Xf neutral_vertices;
  // (3V)×m_id and (3V)×m_exp deltas from the neutral mesh; row 3v+k is coordinate k of vertex v.
  Eigen::MatrixXf identity_basis;
  Eigen::MatrixXf expression_basis;
  // Standard deviation of each identity coefficient (ICT samples α_i ~ N(0, 1): all ones).
  Eigen::VectorXf identity_stddev;
  std::vector<std::string> expression_names;  // ARKit names, in basis order
  // Triangles (3×T vertex ids, counter-clockwise seen from outside), UVs (2×U) and per-triangle UV ids.
  Eigen::Matrix3Xi triangles;
  Eigen::Matrix2Xf uvs;
  Eigen::Matrix3Xi triangle_uvs;
  std::vector<MeshPart> parts;
  // iBUG 68 landmark vertex ids (in kept-vertex numbering), frontal pose.
  std::array<int, kNumLandmarks> landmark_vertex_ids{};
  std::vector<ContourLine> contour_lines;  // one per jaw landmark, 17
  std::string source_description;          // where it was imported from

  int num_vertices() const { return static_cast<int>(neutral_vertices.cols()); }
  int num_identities() const { return static_cast<int>(identity_basis.cols()); }
  int num_expressions() const { return static_cast<int>(expression_basis.cols()); }
  int num_triangles() const { return static_cast<int>(triangles.cols()); }
  // Index of a named expression, or −1.
  int ExpressionIndex(const std::string& name) const;
  // The part that contains `vertex`, or nullptr.
  const MeshPart* PartOf(int vertex) const;

  // Full mesh for given coefficients (α may be shorter than num_identities: the rest are 0).
  Eigen::Matrix3Xf Vertices(const Eigen::VectorXf& identity, const Eigen::VectorXf& expression) const;

  // A 64-bit fingerprint of the geometry, landmarks and names: ties trackers and training sets to it.
  uint64_t Fingerprint() const;
  // Fails with a message naming the inconsistency (sizes, ids out of range, non-finite values).
  void Validate() const;
};

// Fails naming `where` and the coefficient unless every α_i is within kMaxIdentitySigmas (10) standard
// deviations of the model's identity mode i (core/value_ranges.h): the check a .gds reader cannot make
// without the model.
void CheckIdentityWithinModel(const Eigen::VectorXd& identity, const FaceModel& model, const std::string& where);

}  // namespace gombf
