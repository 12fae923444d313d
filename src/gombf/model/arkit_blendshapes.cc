#include "gombf/model/arkit_blendshapes.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cctype>
#include <cmath>

#include "gombf/core/error.h"

namespace gombf {
namespace {

constexpr ArkitSource One(std::string_view arkit, std::string_view model) { return {arkit, {model, {}}, 1}; }
constexpr ArkitSource MeanOf(std::string_view arkit, std::string_view a, std::string_view b) {
  return {arkit, {a, b}, 2};
}
constexpr ArkitSource NoSource(std::string_view arkit) { return {arkit, {}, 0}; }

// Apple's documentation order (ARFaceAnchor.BlendShapeLocation). ICT `_L` = ARKit `Left` (the subject's
// left; see the header and the geometry test).
constexpr std::array<ArkitSource, kArkitBlendshapeCount> kTable = {{
    // Left eye
    One("eyeBlinkLeft", "eyeBlink_L"),
    One("eyeLookDownLeft", "eyeLookDown_L"),
    One("eyeLookInLeft", "eyeLookIn_L"),
    One("eyeLookOutLeft", "eyeLookOut_L"),
    One("eyeLookUpLeft", "eyeLookUp_L"),
    One("eyeSquintLeft", "eyeSquint_L"),
    One("eyeWideLeft", "eyeWide_L"),
    // Right eye
    One("eyeBlinkRight", "eyeBlink_R"),
    One("eyeLookDownRight", "eyeLookDown_R"),
    One("eyeLookInRight", "eyeLookIn_R"),
    One("eyeLookOutRight", "eyeLookOut_R"),
    One("eyeLookUpRight", "eyeLookUp_R"),
    One("eyeSquintRight", "eyeSquint_R"),
    One("eyeWideRight", "eyeWide_R"),
    // Mouth and jaw
    One("jawForward", "jawForward"),
    One("jawLeft", "jawLeft"),
    One("jawRight", "jawRight"),
    One("jawOpen", "jawOpen"),
    One("mouthClose", "mouthClose"),
    One("mouthFunnel", "mouthFunnel"),
    One("mouthPucker", "mouthPucker"),
    One("mouthLeft", "mouthLeft"),
    One("mouthRight", "mouthRight"),
    One("mouthSmileLeft", "mouthSmile_L"),
    One("mouthSmileRight", "mouthSmile_R"),
    One("mouthFrownLeft", "mouthFrown_L"),
    One("mouthFrownRight", "mouthFrown_R"),
    One("mouthDimpleLeft", "mouthDimple_L"),
    One("mouthDimpleRight", "mouthDimple_R"),
    One("mouthStretchLeft", "mouthStretch_L"),
    One("mouthStretchRight", "mouthStretch_R"),
    One("mouthRollLower", "mouthRollLower"),
    One("mouthRollUpper", "mouthRollUpper"),
    One("mouthShrugLower", "mouthShrugLower"),
    One("mouthShrugUpper", "mouthShrugUpper"),
    One("mouthPressLeft", "mouthPress_L"),
    One("mouthPressRight", "mouthPress_R"),
    One("mouthLowerDownLeft", "mouthLowerDown_L"),
    One("mouthLowerDownRight", "mouthLowerDown_R"),
    One("mouthUpperUpLeft", "mouthUpperUp_L"),
    One("mouthUpperUpRight", "mouthUpperUp_R"),
    // Eyebrows
    One("browDownLeft", "browDown_L"),
    One("browDownRight", "browDown_R"),
    MeanOf("browInnerUp", "browInnerUp_L", "browInnerUp_R"),
    One("browOuterUpLeft", "browOuterUp_L"),
    One("browOuterUpRight", "browOuterUp_R"),
    // Cheeks
    MeanOf("cheekPuff", "cheekPuff_L", "cheekPuff_R"),
    One("cheekSquintLeft", "cheekSquint_L"),
    One("cheekSquintRight", "cheekSquint_R"),
    // Nose
    One("noseSneerLeft", "noseSneer_L"),
    One("noseSneerRight", "noseSneer_R"),
    // Tongue: ICT has no tongue shape.
    NoSource("tongueOut"),
}};

constexpr std::array<std::string_view, kArkitBlendshapeCount> MakeNames() {
  std::array<std::string_view, kArkitBlendshapeCount> names{};
  for (int i = 0; i < kArkitBlendshapeCount; ++i) names[i] = kTable[i].arkit_name;
  return names;
}
constexpr std::array<std::string_view, kArkitBlendshapeCount> kNames = MakeNames();

}  // namespace

std::span<const std::string_view> ArkitBlendshapeNames() { return kNames; }

std::span<const ArkitSource> ArkitSourceTable() { return kTable; }

int ArkitBlendshapeIndex(std::string_view arkit_name) {
  const auto it = std::find(kNames.begin(), kNames.end(), arkit_name);
  return it == kNames.end() ? -1 : static_cast<int>(it - kNames.begin());
}

std::string PerfectSyncName(std::string_view arkit_name) {
  GOMBF_CHECK(ArkitBlendshapeIndex(arkit_name) >= 0,
              "PerfectSyncName: '{}' is not one of the 52 ARKit blendshape names", arkit_name);
  std::string name(arkit_name);
  name[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(name[0])));
  return name;
}

ArkitBlendshapeMap::ArkitBlendshapeMap(const std::vector<std::string>& model_expression_names)
    : num_model_expressions_(static_cast<int>(model_expression_names.size())) {
  auto model_index = [&](std::string_view name) {
    const auto it = std::find(model_expression_names.begin(), model_expression_names.end(), name);
    return it == model_expression_names.end() ? -1 : static_cast<int>(it - model_expression_names.begin());
  };
  std::vector<std::string> missing;
  std::vector<bool> used(model_expression_names.size(), false);
  for (int i = 0; i < kArkitBlendshapeCount; ++i) {
    const ArkitSource& row = kTable[i];
    sources_[i].count = row.count;
    for (int k = 0; k < row.count; ++k) {
      const int index = model_index(row.model_names[k]);
      if (index < 0) {
        missing.emplace_back(row.model_names[k]);
      } else {
        sources_[i].index[k] = index;
        used[index] = true;
      }
    }
  }
  std::vector<std::string> unknown;
  for (size_t j = 0; j < model_expression_names.size(); ++j) {
    if (!used[j]) unknown.push_back(model_expression_names[j]);
  }
  GOMBF_CHECK(missing.empty() && unknown.empty(),
              "ARKit blendshape map: the model's {} expression names do not match the ICT/ARKit table ({}{}{})",
              model_expression_names.size(),
              missing.empty() ? std::string() : fmt::format("missing: {}", fmt::join(missing, ", ")),
              !missing.empty() && !unknown.empty() ? "; " : "",
              unknown.empty() ? std::string() : fmt::format("not an ARKit source: {}", fmt::join(unknown, ", ")));
}

std::array<float, kArkitBlendshapeCount> ArkitBlendshapeMap::Map(const Eigen::VectorXd& delta) const {
  GOMBF_CHECK(delta.size() == num_model_expressions_,
              "ARKit blendshape map: {} expression weights given, the model has {}", delta.size(),
              num_model_expressions_);
  std::array<float, kArkitBlendshapeCount> values{};
  for (int i = 0; i < kArkitBlendshapeCount; ++i) {
    const Source& source = sources_[i];
    double sum = 0;
    for (int k = 0; k < source.count; ++k) sum += delta[source.index[k]];
    const double value = source.count > 0 ? sum / source.count : 0.0;
    // std::clamp passes NaN through; a NaN weight means nothing usable, so it reads as the rest pose.
    values[i] = std::isnan(value) ? 0.0f : static_cast<float>(std::clamp(value, 0.0, 1.0));
  }
  return values;
}

}  // namespace gombf
