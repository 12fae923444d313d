// Contour candidate lines for the jaw landmarks (paper IV.C.2 after Zhu et al. [34], HPEN/3DDFA).
// Internal to the model layer: computed once at import and stored in the .gfm.
//
// For jaw landmark j with neutral position p_j, the line is a chain of face-area vertices on the
// horizontal plane y = p_j.y, running from p_j toward the midline up to `inward_fraction` of the
// way to the nose tip's x. The line is cut into equal steps of x; each step contributes the vertex of
// the front (skin) surface closest to the plane. When the head turns, the silhouette on the side that
// turns away slides inward along this line; projection/contour.h picks the candidate outermost in the
// image.
#pragma once

#include <vector>

#include "gombf/model/face_model.h"

namespace gombf::detail {

struct ContourLineOptions {
  // How far the line reaches from the jaw vertex toward the nose tip, as a fraction of their
  // horizontal (x) distance. At 40° of yaw the far-side silhouette sits up to ~45 % of the way in.
  double inward_fraction = 0.6;
  int steps = 24;  // candidates besides the landmark vertex (fewer where a step holds no vertex)
  // Vertices farther than this from the landmark's horizontal plane are not on the line (cm).
  double max_height_offset_cm = 0.5;
  // Only vertices within this depth of the frontmost vertex of their step count: the front surface
  // (not the inner eyelid or lip surfaces behind it), cm.
  double front_surface_depth_cm = 0.5;
};

// One line per jaw landmark (17), from `model`'s neutral mesh, "Face" part and landmark ids. The
// chin (landmark 9) has a line of just its own vertex: it stays on the midline.
std::vector<ContourLine> ComputeContourLines(const FaceModel& model, const ContourLineOptions& options = {});

}  // namespace gombf::detail
