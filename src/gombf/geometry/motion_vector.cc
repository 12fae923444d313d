#include "gombf/geometry/motion_vector.h"

#include "gombf/core/enum_names.h"
#include "gombf/core/error.h"

namespace gombf {

namespace {
constexpr std::array<EnumName<Modality>, 4> kModalityNames{{{Modality::kExpression, "expression"},
                                                            {Modality::kRotation, "rotation"},
                                                            {Modality::kTranslation, "translation"},
                                                            {Modality::kDisplacement, "displacement"}}};
}  // namespace

std::string_view ModalityName(Modality modality) { return NameOf(kModalityNames, modality); }

int MotionLayout::offset(Modality modality) const {
  switch (modality) {
    case Modality::kExpression: return 0;
    case Modality::kRotation: return num_expressions;
    case Modality::kTranslation: return num_expressions + 3;
    case Modality::kDisplacement: return num_expressions + 6;
  }
  return 0;
}

int MotionLayout::length(Modality modality) const {
  switch (modality) {
    case Modality::kExpression: return num_expressions;
    case Modality::kRotation: return 3;
    case Modality::kTranslation: return 3;
    case Modality::kDisplacement: return 2 * kNumLandmarks;
  }
  return 0;
}

MotionVector::MotionVector(int num_expressions)
    : num_expressions_(num_expressions), values_(Eigen::VectorXd::Zero(MotionLayout{num_expressions}.size())) {}

MotionVector::MotionVector(int num_expressions, const Eigen::VectorXd& flat) : num_expressions_(num_expressions) {
  GOMBF_CHECK(flat.size() == MotionLayout{num_expressions}.size(),
              "motion vector has {} values, expected {} for {} expressions", flat.size(),
              MotionLayout{num_expressions}.size(), num_expressions);
  values_ = flat;
}

}  // namespace gombf
