// The sizes of a cascade — what the demo's and the experiments' presets, the tests and the benchmarks
// choose — set onto CascadeOptions in one place. Everything else keeps CascadeOptions' own defaults (the
// ridge λ of 10 among them, which a StageOptions{} would not give: its own default is 0.1).
#pragma once

#include "gombf/regression/cascade.h"

namespace gombf {

// Each size defaults to CascadeOptions' own.
struct CascadeSizes {
  int stages = CascadeOptions{}.stages;                                // T
  int ferns_per_modality = CascadeOptions{}.stage.ferns_per_modality;  // K per modality (GoMBF)
  int ferns = CascadeOptions{}.stage.ferns;                            // K in total (ESR)
  int depth = CascadeOptions{}.stage.depth;                            // F
  int features = CascadeOptions{}.num_features;                        // M
  int expression_starts = CascadeOptions{}.random_expression_starts;   // training starts per image
  int rotation_starts = CascadeOptions{}.random_rotation_starts;
  int translation_starts = CascadeOptions{}.random_translation_starts;
};

// CascadeOptions' defaults with `kind` and `sizes`.
CascadeOptions CascadeWithSizes(const CascadeSizes& sizes, RegressorKind kind = RegressorKind::kGombf);

}  // namespace gombf
