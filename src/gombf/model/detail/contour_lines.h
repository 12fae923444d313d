// Contour candidate lines for the jaw landmarks (paper IV.C.2 after Zhu et al. [34], HPEN/3DDFA).
// Internal to the model layer: computed once at import and stored in the .gfm.
#pragma once

#include <vector>

#include "gombf/model/face_model.h"

namespace gombf::detail {

struct ContourLineOptions {
  // How far the line reaches from the jaw vertex toward the nose tip, as a fraction of their
  // horizontal (x) distance.
  double inward_fraction = 0.55;
  int max_candidates = 24;
  // Vertices whose height differs from the landmark's by more than this are not on the line (cm).
  double max_height_offset_cm = 0.6;
};

// One line per jaw landmark (17), from `model`'s neutral mesh, face part and landmark ids. The chin
// (landmark 9) has a line of just its own vertex.
std::vector<ContourLine> ComputeContourLines(const FaceModel& model, const ContourLineOptions& options = {});

}  // namespace gombf::detail
