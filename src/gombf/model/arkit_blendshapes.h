// The one place that maps the face model's expressions onto Apple ARKit's 52 blendshapes, for every output
// that speaks ARKit names (the VMC and iFacialMocap streams, the Python module).
//
// ICT-FaceKit has 53 expressions named after ARKit with a side suffix (browDown_L, mouthSmile_R, ...).
// The mapping is a table (arkit_blendshapes.cc): each ARKit shape takes one model expression, the mean of
// two (the pairs ICT splits and ARKit has as one), or none (tongueOut: ICT has no tongue shape, always 0).
//
// Side convention, verified on the ICT geometry by ArkitBlendshapes.IctLeftShapesMoveTheSubjectsLeftSide:
// the model frame's +x is the subject's left (iBUG landmark 37, the subject's right eye corner, has
// x = −4.5 cm), and every ICT `_L` expression moves vertices with x > 0, i.e. on the subject's left
// (displacement-weighted mean x between +1.25 cm, mouthLowerDown_L, and +4.7 cm, browOuterUp_L; every `_R`
// mirrors it). ARKit's "Left" is also the subject's left, so `eyeBlink_L` → `eyeBlinkLeft` with no swap.
// `jawLeft` and `mouthLeft` (no suffix in ICT) move the mesh toward +x (mean x displacement +0.59 and
// +0.85 cm), the subject's left, as ARKit's jawLeft / mouthLeft do (ARKit's face space has +x at the
// face's own left).
// A mirrored display (a selfie view) is the receiver's business; the values are never swapped here.
#pragma once

#include <Eigen/Core>

#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace gombf {

inline constexpr int kArkitBlendshapeCount = 52;

// The 52 ARKit names (camelCase, as ARFaceAnchor.BlendShapeLocation spells them) in the order of Apple's
// documentation: left eye, right eye, mouth and jaw, eyebrows, cheeks, nose, tongue.
std::span<const std::string_view> ArkitBlendshapeNames();

// Index of an ARKit name in ArkitBlendshapeNames(), or −1.
int ArkitBlendshapeIndex(std::string_view arkit_name);

// The "Perfect Sync" spelling VRM avatars and VSeeFace use: the ARKit name with its first letter upper
// case (jawOpen → JawOpen, eyeBlinkLeft → EyeBlinkLeft). Fails naming the name if it is not an ARKit name.
std::string PerfectSyncName(std::string_view arkit_name);

// Which model expressions feed one ARKit shape: their mean (0, 1 or 2 of them).
struct ArkitSource {
  std::string_view arkit_name;
  std::array<std::string_view, 2> model_names;  // unused entries are empty
  int count = 0;
};
// The table, one row per ARKit shape in ArkitBlendshapeNames() order (for the ICT model's names).
std::span<const ArkitSource> ArkitSourceTable();

class ArkitBlendshapeMap {
 public:
  // `model_expression_names` in basis order (FaceModel::expression_names). Fails naming every table
  // entry that is missing from them and every model name the table does not use, so a model with other
  // names is refused rather than mapped silently wrong.
  explicit ArkitBlendshapeMap(const std::vector<std::string>& model_expression_names);

  // The 52 ARKit values, in ArkitBlendshapeNames() order, from the model's expression weights δ
  // (size = the number of model names; fails otherwise). A split pair is averaged: ICT's cheekPuff_L/_R
  // and browInnerUp_L/_R are half-face versions of ARKit's one symmetric shape, and the mean is the
  // weight of the symmetric shape that best reproduces the pair's sum (both halves equal → that value;
  // one side only → half, the same motion spread over the whole face). Every value is clamped to [0, 1]
  // (the regressed δ is not); NaN becomes 0.
  std::array<float, kArkitBlendshapeCount> Map(const Eigen::VectorXd& delta) const;

  int num_model_expressions() const { return num_model_expressions_; }

 private:
  struct Source {
    std::array<int, 2> index{-1, -1};
    int count = 0;
  };
  std::array<Source, kArkitBlendshapeCount> sources_{};
  int num_model_expressions_ = 0;
};

}  // namespace gombf
