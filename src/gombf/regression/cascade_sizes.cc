#include "gombf/regression/cascade_sizes.h"

namespace gombf {

CascadeOptions CascadeWithSizes(const CascadeSizes& sizes, RegressorKind kind) {
  CascadeOptions options;
  options.stage.kind = kind;
  options.stage.ferns_per_modality = sizes.ferns_per_modality;
  options.stage.ferns = sizes.ferns;
  options.stage.depth = sizes.depth;
  options.stages = sizes.stages;
  options.num_features = sizes.features;
  options.random_expression_starts = sizes.expression_starts;
  options.random_rotation_starts = sizes.rotation_starts;
  options.random_translation_starts = sizes.translation_starts;
  return options;
}

}  // namespace gombf
