// A hand-made four-vertex face model (a tetrahedron carrying all 68 landmarks) for fast exhaustive
// file-format tests and as the fuzzers' seed: every section of a .gfm is present and small.
#pragma once

#include "gombf/model/face_model.h"

namespace gombf::testing {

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

}  // namespace gombf::testing
