// The .gds training-set file: labelled face images, real (gombf label) or synthetic (gombf synth),
// in one format so the trainer mixes them freely. A versioned gombf container, magic "GOMBFGDS".
// Image paths are stored relative to the .gds file's folder when they lie below it.
// Version 2 adds, per sample, the pixel origin of its 2D labels and the view of the image file the labels
// belong to (mirrored, re-scaled); version 1 files are still read (see TrainingSample::pixel_origin).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "gombf/core/landmarks.h"
#include "gombf/geometry/camera.h"
#include "gombf/geometry/rotation.h"

namespace gombf {

inline constexpr char kTrainingSetMagic[] = "GOMBFGDS";
inline constexpr uint32_t kTrainingSetVersion = 2;

struct TrainingSample {
  std::filesystem::path image;  // absolute after reading
  // The pinhole camera the labels were fitted or rendered with; its width × height is the view's size.
  // All zero until set (a sample read from a file always has a valid one).
  PinholeCamera camera{.focal_length_px = 0, .cx = 0, .cy = 0, .width = 0, .height = 0};
  Eigen::VectorXd identity;                                  // α (m_id)
  Eigen::VectorXd expression;                                // δ (m_exp), in [0, 1]
  EulerAngles rotation;                                      // yaw, pitch, roll, radians (geometry/rotation.h)
  Eigen::Vector3d translation_cm = Eigen::Vector3d::Zero();  // camera frame
  Landmarks2D displacement_px = Landmarks2D::Zero();         // D
  Landmarks2D landmarks_px = Landmarks2D::Zero();            // the 68 target landmarks (annotation or exact)
  double fit_residual = 0;  // mean reprojection residual before D / outer-eye distance (0 if exact)
  std::string source;       // "helen-train", "synth-phong", …
  // The coordinate of the top-left pixel's centre in landmarks_px, the fit's camera and D: 1 for labels
  // made from iBUG .pts files (Matlab convention), 0 for synthetic labels (gombf's renderer). Version 1
  // files did not record it: their samples read as 0 when `source` starts with "synth", else 1.
  double pixel_origin = 1;
  // The view of the image file every other field describes: first mirrored left-right (when `mirrored`),
  // then resized by `image_scale` (≤ 1 shrinks). camera.width/height are the view's size.
  bool mirrored = false;
  double image_scale = 1;
};

struct TrainingSet {
  uint64_t model_fingerprint = 0;  // FaceModel::Fingerprint() of the model the labels belong to
  std::vector<std::string> expression_names;
  std::vector<TrainingSample> samples;
};

void WriteTrainingSet(const std::filesystem::path& path, const TrainingSet& set);
// A sample moved to another pixel origin: landmarks, D and the principal point shift by the difference
// (the 3D fit is unchanged), so samples of both conventions can be mixed exactly.
TrainingSample WithPixelOrigin(const TrainingSample& sample, double pixel_origin);
TrainingSet ReadTrainingSet(const std::filesystem::path& path);
// Concatenates sets made with the same model; fails naming the file whose fingerprint differs. Samples
// are brought to one pixel origin (WithCommonPixelOrigin), so real and synthetic sets mix exactly.
TrainingSet ReadTrainingSets(const std::vector<std::filesystem::path>& paths);
// Every sample moved to the pixel origin most samples have (1 on a tie).
TrainingSet WithCommonPixelOrigin(TrainingSet set);

// The fixed hold-out of gombf's real training faces: about one image in five, chosen by a hash of the
// image's file name (so a face and its mirrored or re-scaled views go together, whatever folder, order or
// subset the set was made from). `gombf train --exclude-holdout` leaves these out and
// `gombf synth warp-video --holdout-only` makes benchmark videos of them only.
bool IsHeldOutImage(const std::filesystem::path& image);

}  // namespace gombf
