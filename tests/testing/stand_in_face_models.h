// Stand-in face models for tests, fuzzers and benchmarks that must not depend on the shared ICT import.
// The third, the procedural face with images to go with it, is in testing/procedural_faces.h.
#pragma once

#include <cstdint>
#include <string>

#include "gombf/core/random.h"
#include "gombf/model/face_model.h"

namespace gombf::testing {

// A hand-made four-vertex face model (a tetrahedron carrying all 68 landmarks) for fast exhaustive
// file-format tests and as the fuzzers' seed: every section of a .gfm is present and small.
inline FaceModel TinyFaceModel() {
  FaceModel model;
  model.neutral_vertices.resize(3, 4);
  model.neutral_vertices << 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1;
  model.identity_basis = Eigen::MatrixXf::Constant(12, 2, 0.25f);
  model.expression_basis = Eigen::MatrixXf::Constant(12, 1, -0.5f);
  model.identity_stddev = Eigen::VectorXf::Ones(2);
  model.expression_names = {"jawOpen"};
  model.triangles.resize(3, 2);
  model.triangles << 0, 0, 1, 2, 2, 3;
  model.uvs = Eigen::Matrix2Xf::Zero(2, 1);
  model.triangle_uvs = Eigen::Matrix3Xi::Zero(3, 2);
  model.parts = {{"Face", 0, 4}};
  for (int i = 0; i < kNumLandmarks; ++i) model.landmark_vertex_ids[i] = i % 4;
  for (int j = 0; j < kNumJawLandmarks; ++j) model.contour_lines.push_back({j, {j % 4, (j + 1) % 4}});
  model.source_description = "tiny test model";
  return model;
}

// A tiny random face model for tracking-layer tests: 120 vertices, landmarks on vertices 0..67, a few
// identity and expression modes, a triangle fan.
inline FaceModel TinyTestFaceModel(int identities = 4, int expressions = 6, uint64_t seed = 7) {
  Rng rng(seed);
  FaceModel model;
  const int vertices = 120;
  model.neutral_vertices.resize(3, vertices);
  for (int v = 0; v < vertices; ++v)
    model.neutral_vertices.col(v) << static_cast<float>(UniformDouble(rng, -7, 7)),
        static_cast<float>(UniformDouble(rng, -9, 9)), static_cast<float>(UniformDouble(rng, 0, 3));
  // A face-like spacing for the outer eye corners (8.9 cm apart, like ICT's).
  model.neutral_vertices.col(36) << -4.45f, 3.0f, 2.0f;
  model.neutral_vertices.col(45) << 4.45f, 3.0f, 2.0f;
  model.identity_basis.resize(3 * vertices, identities);
  model.expression_basis.resize(3 * vertices, expressions);
  for (int i = 0; i < model.identity_basis.size(); ++i)
    model.identity_basis.data()[i] = static_cast<float>(0.3 * StandardNormal(rng));
  for (int i = 0; i < model.expression_basis.size(); ++i)
    model.expression_basis.data()[i] = static_cast<float>(0.5 * StandardNormal(rng));
  model.identity_stddev = Eigen::VectorXf::Ones(identities);
  for (int e = 0; e < expressions; ++e) model.expression_names.push_back("expr" + std::to_string(e));
  model.triangles.resize(3, vertices - 2);
  for (int t = 0; t < vertices - 2; ++t) model.triangles.col(t) << 0, t + 1, t + 2;
  model.parts.push_back({"Face", 0, vertices});
  for (int i = 0; i < kNumLandmarks; ++i) model.landmark_vertex_ids[i] = i;
  model.source_description = "tiny test model";
  return model;
}

}  // namespace gombf::testing
