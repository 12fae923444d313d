// The .gds training-set file: labelled face images, real (gombf label) or synthetic (gombf synth),
// in one format so the trainer mixes them freely. A versioned gombf container, magic "GOMBFGDS".
// Image paths are stored relative to the .gds file's folder when they lie below it.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "gombf/core/landmarks.h"

namespace gombf {

inline constexpr char kTrainingSetMagic[] = "GOMBFGDS";
inline constexpr uint32_t kTrainingSetVersion = 1;

struct TrainingSample {
  std::filesystem::path image;  // absolute after reading
  // Camera (pinhole, see geometry/camera.h).
  double focal_length_px = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
  Eigen::VectorXd identity;     // α (m_id)
  Eigen::VectorXd expression;   // δ (m_exp), in [0, 1]
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();        // yaw, pitch, roll, radians
  Eigen::Vector3d translation_cm = Eigen::Vector3d::Zero();  // camera frame
  Landmarks2D displacement_px = Landmarks2D::Zero();         // D
  Landmarks2D landmarks_px = Landmarks2D::Zero();            // the 68 target landmarks (annotation or exact)
  double fit_residual = 0;      // mean reprojection residual before D / outer-eye distance (0 if exact)
  std::string source;           // "helen-train", "synth-phong", …
};

struct TrainingSet {
  uint64_t model_fingerprint = 0;  // FaceModel::Fingerprint() of the model the labels belong to
  std::vector<std::string> expression_names;
  std::vector<TrainingSample> samples;
};

void WriteTrainingSet(const std::filesystem::path& path, const TrainingSet& set);
TrainingSet ReadTrainingSet(const std::filesystem::path& path);
// Concatenates sets made with the same model; fails naming the file whose fingerprint differs.
TrainingSet ReadTrainingSets(const std::vector<std::filesystem::path>& paths);

}  // namespace gombf
