#include "gombf/model/detail/contour_lines.h"

#include <cmath>
#include <limits>

#include "gombf/core/error.h"

namespace gombf::detail {

std::vector<ContourLine> ComputeContourLines(const FaceModel& model, const ContourLineOptions& options) {
  const MeshPart* face = nullptr;
  for (const auto& part : model.parts)
    if (part.name == "Face") face = &part;
  GOMBF_CHECK(face != nullptr, "contour lines: the model has no \"Face\" part");
  const auto& X = model.neutral_vertices;
  const Eigen::Vector3f nose = X.col(model.landmark_vertex_ids[kNoseTip]);
  std::vector<ContourLine> lines(kNumJawLandmarks);
  for (int j = 0; j < kNumJawLandmarks; ++j) {
    ContourLine& line = lines[j];
    line.landmark = j;
    const int landmark_vertex = model.landmark_vertex_ids[j];
    line.vertex_ids = {landmark_vertex};
    if (j == kChin) continue;  // the chin is on the midline: it does not slide
    const Eigen::Vector3f start = X.col(landmark_vertex);
    const double reach = options.inward_fraction * (nose.x() - start.x());  // signed, toward the midline
    // One candidate per equal step of x inward: in each step, the face vertex closest to the landmark's
    // horizontal plane, on the landmark's side of the face's front (z above the landmark's minus a margin
    // keeps the back of the jaw out).
    const int bins = options.max_candidates;
    std::vector<int> best(bins, -1);
    std::vector<double> best_offset(bins, options.max_height_offset_cm);
    for (int v = face->first_vertex; v < face->first_vertex + face->vertex_count; ++v) {
      const Eigen::Vector3f p = X.col(v);
      const double s = (p.x() - start.x()) / reach;  // 0 at the landmark, 1 at the end of the line
      if (!(s > 0 && s <= 1)) continue;
      if (p.z() < start.z() - 0.5) continue;
      const double offset = std::abs(p.y() - start.y());
      const int bin = std::min(bins - 1, static_cast<int>(s * bins));
      if (offset < best_offset[bin]) {
        best_offset[bin] = offset;
        best[bin] = v;
      }
    }
    for (int v : best)
      if (v >= 0) line.vertex_ids.push_back(v);
  }
  return lines;
}

}  // namespace gombf::detail
