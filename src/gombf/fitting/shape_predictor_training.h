// Training dlib's 68-point shape predictor (Kazemi & Sullivan's ensemble of regression trees,
// dlib::shape_predictor_trainer) on gombf's own training split, and evaluating a predictor on stills.
//
// Why: the shipped model (/usr/share/dlib/shape_predictor_68_face_landmarks.dat, Debian libdlib-data)
// was trained on iBUG 300-W, whose training part holds all of AFW and HELEN-train — the benchmark's
// hold-out (io/training_set.h IsHeldOutImage) included. A predictor trained here with the hold-out left
// out is the fair "dlib per frame" baseline (docs/fitting.md "A fair dlib baseline").
//
// Samples: every annotated face of the folders (io/face_folder.h: image + .pts), optionally also
// flipped left-right (cv::flip and MirrorLandmarks, partners swapped). The image is decoded as BGR and
// turned grey with cv::cvtColor, as `gombf track-vs-dlib` feeds dlib. Each face's box is the one the
// benchmark gives dlib at test time (TrainingBoxSource: by default the Haar detection on the face through
// DlibBoxFromHaarBox, else DlibBoxFromLandmarks(annotation)), rounded as LandmarkDetector::Detect rounds it.
// The .pts points (top-left pixel centre (1, 1)) become dlib's 0-based integer parts (x − 1, rounded);
// LandmarkDetector adds the 1 back.
//
// Determinism: the same seed and thread count give the same file. dlib sums the residuals of a tree in
// one float block per thread, so another thread count may round differently (unlike gombf's own trainers).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "gombf/core/landmarks.h"
#include "gombf/fitting/landmark_detector.h"

namespace gombf {

// Where a training sample's face box comes from.
enum class TrainingBoxSource {
  // The Haar detection on the face (the detection overlapping the annotation's Haar-convention box most,
  // IoU ≥ 0.3) through DlibBoxFromHaarBox — what track-vs-dlib gives dlib on a frame, with the detector's
  // scatter — else (no detection on the face) DlibBoxFromLandmarks(annotation), the benchmark's fallback.
  kHaarElseAnnotation,
  // DlibBoxFromLandmarks(annotation) for every sample: the Haar convention without the scatter. A
  // predictor trained so is fragile to real detector boxes (measured: docs/fitting.md).
  kAnnotation,
};

struct ShapePredictorTrainingOptions {
  std::vector<std::filesystem::path> face_folders;
  TrainingBoxSource boxes = TrainingBoxSource::kHaarElseAnnotation;
  bool exclude_holdout = true;  // leave out the fixed hold-out (IsHeldOutImage)
  bool mirror = true;           // also every face flipped left-right (twice the samples)
  // dlib::shape_predictor_trainer's parameters, at dlib's defaults (those of the shipped model).
  int cascade_depth = 10;                  // cascade levels
  int num_trees_per_cascade_level = 500;   // regression trees per level
  int tree_depth = 4;                      // splits per tree path (2^depth leaves)
  double nu = 0.1;                         // shrinkage of each tree's leaves, (0, 1]
  int oversampling_amount = 20;            // random start shapes per sample
  int feature_pool_size = 400;             // pixels sampled per cascade level
  double lambda = 0.1;                     // prior on the distance between a split's two pixels
  int num_test_splits = 20;                // random splits tried per node
  double feature_pool_region_padding = 0;  // the pixels' region around the mean shape, > −0.5
  uint64_t seed = 1;                       // dlib's random seed (as its decimal string)
  int threads = 0;                         // dlib's thread pool; 0: all cores
  int limit = 0;                           // per folder: only the first N faces used (after the hold-out); 0 all
  bool progress = true;                    // dlib's progress line (stdout) and log lines
  bool evaluate_training_error = true;     // predict every training sample with the written file

  // Fails naming the first bad option and its range ("shape predictor training: tree_depth 0 must be in
  // 1..12"); also when no face folder is given or one is not a folder.
  void Validate() const;
};

struct SkippedFace {
  std::filesystem::path image;
  std::string reason;
};

struct ShapePredictorTrainingSummary {
  std::filesystem::path output;
  size_t faces_listed = 0;  // annotated faces in the folders (image + .pts)
  size_t images_used = 0;   // images in the training set
  size_t samples = 0;       // training samples: images_used, twice with mirror
  size_t held_out_left_out = 0;
  size_t haar_boxes = 0, annotation_boxes = 0;  // samples boxed by each source (they sum to `samples`)
  std::vector<std::filesystem::path> held_out;  // the images left out as hold-out (listing order)
  std::vector<SkippedFace> skipped;             // unreadable image, bad annotation, … (listing order)
  // 66-point error of the written predictor on its own training samples (NaN when not evaluated).
  double training_error_mean = 0, training_error_median = 0;
  double seconds = 0;           // the whole call (decode, train, write, evaluate)
  double training_seconds = 0;  // dlib's trainer alone
  int threads = 0;              // threads dlib used
};

// Trains and writes `output` atomically (a temporary name, renamed once complete: an interrupted run
// leaves nothing under the final name). Fails when no face is usable.
ShapePredictorTrainingSummary TrainShapePredictor(const ShapePredictorTrainingOptions& options,
                                                  const std::filesystem::path& output);
std::string FormatTrainingSummary(const ShapePredictorTrainingSummary& summary);

// Which faces of a folder an evaluation uses.
enum class HoldoutSelection { kHoldoutOnly, kTrainingOnly, kAll };

// The box a still is predicted from.
enum class StillBox {
  kFromAnnotation,  // DlibBoxFromLandmarks(annotation): the Haar convention without the detector's scatter
  kHaar,            // the Haar detection that overlaps the annotation's Haar-convention box most (IoU ≥ 0.3),
                    // through DlibBoxFromHaarBox, as track-vs-dlib does on every frame
};

struct StillEvaluationOptions {
  HoldoutSelection selection = HoldoutSelection::kHoldoutOnly;
  StillBox box = StillBox::kFromAnnotation;
  // > 0: each image is first resized (cv::INTER_AREA, labels mapped exactly) so the annotation's outer-eye
  // distance is this many pixels, e.g. 70 for the tracking benchmark's webcam scale.
  double eye_distance_px = 0;
  int threads = 0;  // 0: all cores; the result does not depend on it
  void Validate() const;
};

struct StillFaceError {
  std::filesystem::path image;
  double error_66 = 0, error_68 = 0;  // core/landmarks.h NormalizedLandmarkError
};
struct StillEvaluation {
  std::vector<StillFaceError> faces;  // listing order, folders in the order given
  std::vector<SkippedFace> skipped;   // unusable faces, and with StillBox::kHaar the faces Haar does not find
  size_t haar_misses = 0;             // of `skipped`: no Haar box on the face
  double mean_66 = 0, median_66 = 0, mean_68 = 0, median_68 = 0;  // NaN when no face
};

// The predictor on every selected still of the folders, on the grey image (cv::cvtColor of the BGR
// decode, as in training and in track-vs-dlib), from the box `options.box` says.
StillEvaluation EvaluateShapePredictorOnStills(const LandmarkDetector& predictor,
                                               const std::vector<std::filesystem::path>& face_folders,
                                               const StillEvaluationOptions& options = {});

}  // namespace gombf
