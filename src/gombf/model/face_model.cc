#include "gombf/model/face_model.h"

#include <cmath>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/value_ranges.h"

namespace gombf {

int FaceModel::ExpressionIndex(const std::string& name) const {
  for (size_t i = 0; i < expression_names.size(); ++i)
    if (expression_names[i] == name) return static_cast<int>(i);
  return -1;
}

const MeshPart* FaceModel::PartOf(int vertex) const {
  for (const auto& part : parts)
    if (vertex >= part.first_vertex && vertex < part.first_vertex + part.vertex_count) return &part;
  return nullptr;
}

Eigen::Matrix3Xf FaceModel::Vertices(const Eigen::VectorXf& identity, const Eigen::VectorXf& expression) const {
  GOMBF_CHECK(identity.size() <= num_identities(), "face model: {} identity coefficients given, model has {}",
              identity.size(), num_identities());
  GOMBF_CHECK(expression.size() <= num_expressions(), "face model: {} expression weights given, model has {}",
              expression.size(), num_expressions());
  Eigen::VectorXf flat = Eigen::Map<const Eigen::VectorXf>(neutral_vertices.data(), neutral_vertices.size());
  if (identity.size() > 0) flat += identity_basis.leftCols(identity.size()) * identity;
  if (expression.size() > 0) flat += expression_basis.leftCols(expression.size()) * expression;
  return Eigen::Map<const Eigen::Matrix3Xf>(flat.data(), 3, num_vertices());
}

uint64_t FaceModel::Fingerprint() const {
  auto bytes_of = [](const auto& matrix) {
    return std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(matrix.data()),
                                    sizeof(*matrix.data()) * matrix.size());
  };
  uint64_t hash = Fingerprint64(bytes_of(neutral_vertices));
  hash = Fingerprint64(bytes_of(identity_basis), hash);
  hash = Fingerprint64(bytes_of(expression_basis), hash);
  hash = Fingerprint64(bytes_of(triangles), hash);
  hash = Fingerprint64(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(landmark_vertex_ids.data()),
                                                sizeof(landmark_vertex_ids)),
                       hash);
  for (const auto& name : expression_names)
    hash = Fingerprint64(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(name.data()), name.size()), hash);
  return hash;
}

void FaceModel::Validate() const {
  const int V = num_vertices();
  GOMBF_CHECK(V > 0, "face model: no vertices");
  GOMBF_CHECK(identity_basis.rows() == 3 * V, "face model: identity basis has {} rows, expected 3x{} vertices",
              identity_basis.rows(), V);
  GOMBF_CHECK(expression_basis.rows() == 3 * V, "face model: expression basis has {} rows, expected 3x{} vertices",
              expression_basis.rows(), V);
  GOMBF_CHECK(identity_stddev.size() == num_identities(), "face model: {} identity deviations for {} identities",
              identity_stddev.size(), num_identities());
  GOMBF_CHECK(static_cast<int>(expression_names.size()) == num_expressions(),
              "face model: {} expression names for {} expressions", expression_names.size(), num_expressions());
  // The first non-finite value by name and index, e.g. "face model: identity_basis[12, 3] = nan is not finite".
  const auto check_finite = [](const auto& matrix, const char* field) {
    if (matrix.allFinite()) return;
    for (Eigen::Index c = 0; c < matrix.cols(); ++c)
      for (Eigen::Index r = 0; r < matrix.rows(); ++r)
        GOMBF_CHECK(std::isfinite(matrix(r, c)), "face model: {}[{}, {}] = {} is not finite", field, r, c,
                    matrix(r, c));
  };
  check_finite(neutral_vertices, "neutral_vertices");
  check_finite(identity_basis, "identity_basis");
  check_finite(expression_basis, "expression_basis");
  check_finite(uvs, "uvs");
  for (Eigen::Index i = 0; i < identity_stddev.size(); ++i)
    GOMBF_CHECK(std::isfinite(identity_stddev(i)) && identity_stddev(i) > 0,
                "face model: identity_stddev[{}] = {} is not a finite positive number", i, identity_stddev(i));
  GOMBF_CHECK(triangles.size() == 0 || (triangles.minCoeff() >= 0 && triangles.maxCoeff() < V),
              "face model: triangle vertex id out of range [0, {})", V);
  GOMBF_CHECK(triangle_uvs.cols() == 0 || triangle_uvs.cols() == triangles.cols(),
              "face model: {} UV triangles for {} triangles", triangle_uvs.cols(), triangles.cols());
  GOMBF_CHECK(triangle_uvs.size() == 0 || (triangle_uvs.minCoeff() >= 0 && triangle_uvs.maxCoeff() < uvs.cols()),
              "face model: triangle UV id out of range [0, {})", uvs.cols());
  for (int i = 0; i < kNumLandmarks; ++i)
    GOMBF_CHECK(landmark_vertex_ids[i] >= 0 && landmark_vertex_ids[i] < V,
                "face model: landmark {} has vertex id {} outside [0, {})", i + 1, landmark_vertex_ids[i], V);
  GOMBF_CHECK(contour_lines.empty() || contour_lines.size() == kNumJawLandmarks,
              "face model: {} contour lines, expected {}", contour_lines.size(), kNumJawLandmarks);
  for (const auto& line : contour_lines) {
    GOMBF_CHECK(line.landmark >= 0 && line.landmark < kNumJawLandmarks && !line.vertex_ids.empty(),
                "face model: malformed contour line for landmark {}", line.landmark + 1);
    for (int v : line.vertex_ids)
      GOMBF_CHECK(v >= 0 && v < V, "face model: contour line {} has vertex id {} outside [0, {})", line.landmark + 1, v,
                  V);
  }
}

void CheckIdentityWithinModel(const Eigen::VectorXd& identity, const FaceModel& model, const std::string& where) {
  GOMBF_CHECK(identity.size() <= model.num_identities(), "{}: {} identity coefficients, the face model has {}", where,
              identity.size(), model.num_identities());
  for (Eigen::Index i = 0; i < identity.size(); ++i) {
    const double limit = kMaxIdentitySigmas * model.identity_stddev(i);
    GOMBF_CHECK(std::abs(identity(i)) <= limit,
                "{}: identity[{}] = {} is not in [{}, {}] ({} standard deviations of the model)", where, i, identity(i),
                -limit, limit, kMaxIdentitySigmas);
  }
}

}  // namespace gombf
