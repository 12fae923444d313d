// The .gmbf tracker file: a trained cascade plus what the tracker needs at run time, in a gombf
// container (core/binary_file.h), magic "GOMBFTRK", version 3. A file written after every training
// stage is also the checkpoint that `gombf train --resume` continues from.
//
// Sections (in this order; every section must be present):
//   HEAD  u64 face-model fingerprint; u32 count + strings: expression names (model order)
//   OPTS  CascadeOptions (see CascadeOptions::Serialize)
//   FREF  FeatureReference: mean normalised landmarks (2×68 f64 matrix), Delaunay triangles
//   FEAT  u32 stage count; per stage the M feature points (ShapeIndexedFeatures::Serialize)
//   STGS  u32 stage count; per stage StageRegressor::Serialize
//   TEXP  the training expression set: m_exp × N f64 matrix, one column per training image (IV.C.2)
//   TRST  training state: stages planned, stages trained, training-data fingerprint, data paths
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "gombf/model/face_model.h"
#include "gombf/regression/cascade.h"

namespace gombf {

inline constexpr char kTrackerMagic[] = "GOMBFTRK";
// Version 2 added the ridge λ candidates (OPTS) and the λ of every stage (TRST); version 1 files are
// still read (no candidates; every stage used the options' λ).
// Version 3 added CascadeOptions' global_refit and scale_free_targets (OPTS) and the labels' pixel
// origin (TRST); older files read as "re-fitted" (the only kind they could hold when written with the
// re-fit), pixel targets, and origin 1.
// Version 4 added StageOptions' displacement_ridge_lambda (OPTS); older files read as 0 (D takes λ).
inline constexpr uint32_t kTrackerVersion = 4;
inline constexpr uint32_t kOldestTrackerVersion = 1;

// What `--resume` needs beyond the stages: the pairs are re-generated from the options' seed and the
// earlier stages re-applied, so nothing per pair is stored.
struct TrackerTrainingState {
  int stages_planned = 0;                  // T asked for
  uint64_t training_data_fingerprint = 0;  // of the labels and image paths used (see cascade_trainer.h)
  int training_images = 0;
  std::vector<std::string> data_files;  // the .gds files, as given
  // Per trained stage, the relative ridge λ its global step used (chosen on validation data when the
  // options give candidates); 0 for ESR and stages without the global step.
  std::vector<double> stage_ridge_lambdas;
  // The pixel origin of the training labels (io/training_set.h): the tracker's landmarks are in this
  // convention (1: iBUG .pts, the top-left pixel centre at (1, 1); 0: gombf's synthetic labels).
  double pixel_origin = 1;
};

struct TrainedTracker {
  uint64_t model_fingerprint = 0;             // FaceModel::Fingerprint() of the training labels' model
  std::vector<std::string> expression_names;  // the model's, in δ order
  CascadeRegressor cascade;
  Eigen::MatrixXd training_expressions;  // m_exp × N_images: every training δ (L-nearest init)
  TrackerTrainingState training;

  // False for a checkpoint that stopped before its planned stages.
  bool complete() const { return cascade.num_stages() >= training.stages_planned; }
};

void WriteTrackerFile(const std::filesystem::path& path, const TrainedTracker& tracker);  // atomic

// A copy whose leaves are stored at the same or a coarser precision (StageRegressor::WithLeafPrecision;
// a finer one is refused). int16 → int8 halves the leaf tables; `gombf tracker-convert`.
TrainedTracker TrackerWithLeafPrecision(const TrainedTracker& tracker, LeafPrecision precision);
// A complete tracker of the first `stages` stages (1 ≤ stages ≤ the tracker's): the later stages'
// small corrections dropped for a cheaper frame; `gombf tracker-convert --stages`.
TrainedTracker TrackerWithFirstStages(const TrainedTracker& tracker, int stages);
// Reads and validates (container checksum, section sizes, consistency of stages and options).
TrainedTracker ReadTrackerFile(const std::filesystem::path& path);
// Same, and fails naming both fingerprints when the tracker was trained with another face model
// (or the expression names differ).
TrainedTracker ReadTrackerFile(const std::filesystem::path& path, const FaceModel& model);
// `model_fingerprint`: model.Fingerprint() when the caller has it (ReadFaceModel gives it without
// hashing the model again); computed otherwise.
void CheckTrackerMatchesModel(const TrainedTracker& tracker, const FaceModel& model, const std::string& name_for_errors,
                              std::optional<uint64_t> model_fingerprint = std::nullopt);

// In-memory forms, for tests and fuzzing.
std::vector<uint8_t> EncodeTrackerFile(const TrainedTracker& tracker);
TrainedTracker DecodeTrackerFile(std::span<const uint8_t> bytes, const std::string& name_for_errors);

}  // namespace gombf
