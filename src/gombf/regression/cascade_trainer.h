// Training GoMBF-Cascade (paper IV.C.1): guess-truth pairs, then T stages of
//   features at the current landmarks → targets ΔP̂ = P̂ − P → StageRegressor::Train → P += ΔP
// with a log line and a checkpoint (a partial .gmbf) after every stage. A checkpoint stores no pairs:
// resuming re-generates them from the seed and re-applies the stages already trained, which gives the
// same state bit for bit.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "gombf/io/training_set.h"
#include "gombf/model/face_model.h"
#include "gombf/regression/cascade.h"
#include "gombf/regression/tracker_file.h"
#include "gombf/regression/training_views.h"

namespace gombf {

// A labelled set with its images decoded once to 8-bit grey (the whole training keeps them in memory).
struct LabelledImages {
  const TrainingSet* set = nullptr;
  std::vector<cv::Mat> grey;  // one per sample, CV_8UC1
};
// Decodes every sample's image (in parallel); fails naming an unreadable file or a size that differs
// from the sample's camera.
// `photometric` (optional): a share of the views degraded as training_views.h says (view i draws with
// index i).
LabelledImages LoadGreyImages(const TrainingSet& set, bool show_progress = false,
                              const PhotometricViewOptions* photometric = nullptr);

// A fingerprint of the labels and image paths, stored in the checkpoint so --resume refuses other data.
uint64_t TrainingDataFingerprint(const TrainingSet& set);

// Errors of a set of pairs at one point of training.
struct PairErrors {
  int pairs = 0;
  double landmark_error_mean = 0;  // normalised 66-point error (core/landmarks.h) of P incl. D
  double landmark_error_median = 0;
  // RMS of P̂ − P per modality: δ (weights), θ (degrees), t (cm), D (pixels).
  std::array<double, 4> rmse{};
};

struct StageLog {
  int stage = 0;  // 0: the starts, before any stage
  PairErrors training;
  std::optional<PairErrors> validation;
  double seconds_features = 0;   // extraction + targets
  double seconds_regressor = 0;  // StageRegressor::Train
  double seconds_apply = 0;      // prediction on all pairs (and validation)
  StageTrainingReport report;
};

struct CascadeTrainerOptions {
  CascadeOptions cascade;
  std::filesystem::path checkpoint;     // written after every stage when not empty
  std::vector<std::string> data_files;  // recorded in the tracker file
  bool show_progress = false;
  // Called after every stage (and once for stage 0, the starts) with the log line.
  std::function<void(const StageLog&)> on_stage;
  // Polled between stages: true stops after the current stage (the checkpoint keeps it).
  std::function<bool()> should_stop;
};

// Trains (or, with `resume`, continues) a cascade. `validation` may be null. The returned tracker has
// the stages trained so far (fewer than planned if stopped).
TrainedTracker TrainCascade(const FaceModel& model, const LabelledImages& training, const LabelledImages* validation,
                            const CascadeTrainerOptions& options, const TrainedTracker* resume = nullptr);

}  // namespace gombf
