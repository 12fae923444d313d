// Neutral (rest-face) calibration of the blendshapes.
//
// A user's relaxed face rarely regresses to δ = 0: a slight smile, brows a little up, a jaw not quite
// closed. NeutralCalibration records the mean δ over the first N tracked frames (the user looks at the
// camera with a relaxed face) and from then on reports each weight relative to it, rescaled so that a full
// expression still reaches 1:
//   w' = clamp((w − n) / (1 − n), 0, 1)
// (n is stored clamped to [0, kMaxNeutralWeight], so the rescaling never divides by less than 0.05).
// While it records, frames are reported relative to the mean of the frames recorded so far.
// Post-processing only, like the smoothing: the tracker's own state never sees it.
//
// The rest face is kept in a small JSON file so a user calibrates once (`gombf track --neutral-save FILE`,
// then `--neutral FILE`):
//   {"format": "gombf-neutral-face", "version": 1, "frames": N,
//    "expression_names": ["browDownLeft", ...], "neutral": [0.02, ...]}
// The reader checks every field (format, version, frames ≥ 1, names non-empty and unique, one finite
// weight in [0, kMaxNeutralWeight] per name) and the user of the file checks the names against the model's.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "gombf/tracking/frame_result.h"

namespace gombf {

inline constexpr double kMaxNeutralWeight = 0.95;
inline constexpr int kNeutralFileVersion = 1;

struct NeutralFace {
  std::vector<std::string> expression_names;  // the model's, in basis order
  Eigen::VectorXd weights;                    // the rest face's δ, each in [0, kMaxNeutralWeight]
  int frames = 0;                             // tracked frames it was recorded over
  // Fails naming `context` (a file, "NeutralFace") and the field.
  void Validate(std::string_view context) const;
  // Fails unless the names are `expression_names` in the same order (a file from another model).
  void CheckNames(const std::vector<std::string>& expression_names, std::string_view context) const;
};

// w' = clamp((w − n) / (1 − n), 0, 1) per expression (sizes must agree).
Eigen::VectorXd ExpressionRelativeToNeutral(const Eigen::VectorXd& weights, const Eigen::VectorXd& neutral);

class NeutralCalibration {
 public:
  // Records the rest face over the first `frames_to_record` (≥ 1) frames with a face.
  NeutralCalibration(std::vector<std::string> expression_names, int frames_to_record);
  // Applies a known rest face (e.g. from ReadNeutralFaceFile).
  explicit NeutralCalibration(NeutralFace neutral);

  // `result` with its expression weights relative to the rest face (a frame without a face unchanged).
  // While recording, a frame with a face is added to the rest face first.
  FrameResult Apply(const FrameResult& result);

  bool recording() const { return frames_recorded_ < frames_to_record_; }
  int frames_recorded() const { return frames_recorded_; }
  int frames_to_record() const { return frames_to_record_; }
  // The rest face so far (the mean of the frames recorded); valid once a frame was recorded.
  NeutralFace neutral() const;

 private:
  std::vector<std::string> expression_names_;
  int frames_to_record_ = 0;
  int frames_recorded_ = 0;
  Eigen::VectorXd sum_;      // while recording
  Eigen::VectorXd neutral_;  // clamped mean
};

// Written atomically; validates first.
void WriteNeutralFaceFile(const std::filesystem::path& path, const NeutralFace& neutral);
// Fails naming the file and the field for a missing, malformed or out-of-range value.
NeutralFace ReadNeutralFaceFile(const std::filesystem::path& path);

}  // namespace gombf
