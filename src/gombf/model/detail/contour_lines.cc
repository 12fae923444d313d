#include "gombf/model/detail/contour_lines.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gombf/core/error.h"

namespace gombf::detail {

std::vector<ContourLine> ComputeContourLines(const FaceModel& model, const ContourLineOptions& options) {
  const MeshPart* face = nullptr;
  for (const auto& part : model.parts)
    if (part.name == "Face") face = &part;
  GOMBF_CHECK(face != nullptr, "contour lines: the model has no \"Face\" part");
  GOMBF_CHECK(options.steps > 0 && options.inward_fraction > 0 && options.inward_fraction < 1,
              "contour lines: steps must be positive and the inward fraction in (0, 1)");
  const Eigen::Matrix3Xf& X = model.neutral_vertices;
  const float midline_x = X(0, model.landmark_vertex_ids[kNoseTip]);
  std::vector<ContourLine> lines(kNumJawLandmarks);
  for (int j = 0; j < kNumJawLandmarks; ++j) {
    ContourLine& line = lines[j];
    line.landmark = j;
    const int landmark_vertex = model.landmark_vertex_ids[j];
    line.vertex_ids = {landmark_vertex};
    const Eigen::Vector3f start = X.col(landmark_vertex);
    const double reach = options.inward_fraction * (midline_x - start.x());  // signed: toward the midline
    if (j == kChin || std::abs(reach) < 1e-3) continue;

    // Which step of the line a vertex falls in, or -1 when it is off the line.
    auto step_of = [&](int v) {
      const Eigen::Vector3f p = X.col(v);
      if (std::abs(p.y() - start.y()) > options.max_height_offset_cm) return -1;
      const double s = (p.x() - start.x()) / reach;  // 0 at the landmark, 1 at the end of the line
      if (!(s > 0 && s <= 1)) return -1;
      return std::min(options.steps - 1, static_cast<int>(s * options.steps));
    };
    std::vector<float> front_z(options.steps, -std::numeric_limits<float>::infinity());
    for (int v = face->first_vertex; v < face->first_vertex + face->vertex_count; ++v)
      if (const int step = step_of(v); step >= 0) front_z[step] = std::max(front_z[step], X(2, v));
    std::vector<int> best(options.steps, -1);
    std::vector<float> best_offset(options.steps, std::numeric_limits<float>::infinity());
    for (int v = face->first_vertex; v < face->first_vertex + face->vertex_count; ++v) {
      const int step = step_of(v);
      if (step < 0 || X(2, v) < front_z[step] - options.front_surface_depth_cm || v == landmark_vertex) continue;
      const float offset = std::abs(X(1, v) - start.y());
      if (offset < best_offset[step]) {
        best_offset[step] = offset;
        best[step] = v;
      }
    }
    std::vector<int> candidates;
    for (int v : best)
      if (v >= 0) candidates.push_back(v);
    // Ordered by distance from the landmark vertex, so the line reads from the jaw inward.
    std::sort(candidates.begin(), candidates.end(),
              [&](int a, int b) { return (X.col(a) - start).squaredNorm() < (X.col(b) - start).squaredNorm(); });
    // Keep the line monotone in depth: each candidate lies in front of (larger z than) the one before.
    // On the turning-away side the silhouette then slides inward smoothly, and on the side turning
    // toward the camera the frontal vertex stays outermost for any yaw (outward there is
    // |x|·cos θ − z·sin θ, which falls along a line whose |x| falls and z rises). Under the chin the
    // surface is nearly horizontal and vertices nearest the plane can sit behind their predecessors.
    float last_z = start.z();
    for (int v : candidates) {
      if (X(2, v) <= last_z) continue;
      line.vertex_ids.push_back(v);
      last_z = X(2, v);
    }
  }
  return lines;
}

}  // namespace gombf::detail
