// Labelling real images for training (`gombf label`): for each image, the 68 target landmarks (its
// human .pts, a 300W-3D / AFLW2000-3D .mat, or Haar + dlib detection), the Eq. 10 fit (or its 3D
// variant for .mat labels), and one TrainingSample: image, camera, α, δ, θ, t, D, landmarks, residual.
// Images that cannot be labelled are skipped and reported by name with the reason.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "gombf/fitting/face_detector.h"
#include "gombf/fitting/landmark_fit.h"
#include "gombf/geometry/camera.h"
#include "gombf/io/training_set.h"
#include "gombf/model/face_model.h"
#include "gombf/model/landmark_basis.h"

namespace gombf {

enum class LabelSource {
  kPts,     // image + iBUG .pts beside it (io/face_folder.h)
  kDetect,  // Haar + dlib on every image (annotated or not); a .pts, where present, is used to measure
            // the detector's landmark error only
  kMat,     // 300W-3D / AFLW2000-3D .mat beside the image: the 3D fit variant (pt3d_68)
};

struct LabelOptions {
  LabelSource source = LabelSource::kPts;
  FitOptions fit;
  FaceDetectorOptions detector;
  std::filesystem::path shape_predictor;  // empty: DefaultShapePredictorPath()
  int threads = 0;                        // 0: all cores
  int limit = 0;                          // label at most N images (the first N in listing order); 0: all
  std::string source_name;                // TrainingSample::source; empty: the folder's name
  std::filesystem::path overlay_dir;      // empty: none; else one overlay per image + contact_sheet.jpg
  int contact_sheet_faces = 24;           // random faces on the contact sheet
  uint64_t seed = 1;                      // picks the contact-sheet faces
  bool progress = true;
  CameraSpec camera;  // intrinsics; default: PinholeCamera::Default per image size
  // Also label every image flipped left-right (a second sample with `mirrored` set, fitted to the
  // mirrored annotation): twice the real training signal, and both head-turn directions alike.
  bool mirror = false;

  void Validate() const;
};

struct SkippedImage {
  std::filesystem::path image;
  std::string reason;  // "no face found", "unreadable image: …", "bad annotation: …"
};

struct Distribution {
  size_t count = 0;
  double mean = 0, median = 0, p90 = 0, max = 0;
  static Distribution Of(std::vector<double> values);
};

struct LabelReport {
  TrainingSet set;                    // in listing order (independent of the thread count); with
                                      // mirror, each image's mirrored sample follows its own
  std::vector<SkippedImage> skipped;  // in listing order
  size_t images_considered = 0;
  // Images never attempted because SIGINT/SIGTERM came first: the set is complete only when this is 0
  // (a signal that arrives after the last image leaves a complete set).
  size_t images_interrupted = 0;
  Distribution residual_share;  // fit residual before D / outer-eye distance
  Distribution fit_ms;          // per-image fit CPU time (thread CPU clock, ms)
  // kDetect on annotated images: dlib's error against the .pts (66-point metric), and how many of
  // the annotated images had a face found.
  Distribution detection_error;
  size_t annotated_images = 0, annotated_faces_found = 0;
  std::filesystem::path contact_sheet;  // written when overlays are
};

// Labels every image under `images_dir` (recursively). Fails only on bad options or an unreadable
// folder; per-image problems end in `skipped`.
LabelReport LabelImages(const FaceModel& model, const LandmarkBasis& basis, const std::filesystem::path& images_dir,
                        const LabelOptions& options);

// A human-readable summary (counts, skipped images with reasons, residual distribution).
std::string FormatLabelReport(const LabelReport& report);

}  // namespace gombf
