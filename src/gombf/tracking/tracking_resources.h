// What `gombf track` loads before the first frame: the face model, its landmark sub-basis, the trained
// tracker (checked against the model), the Eq. 10 fitter, dlib's shape predictor and dlib's HOG face
// detector (for the face search). The tracker file and the HOG detector load on their own threads while
// dlib's 100 MB predictor and then the model load on the caller's; the result is the same as loading
// them one after the other.
#pragma once

#include <filesystem>
#include <optional>
#include <memory>

#include "gombf/fitting/face_search.h"
#include "gombf/fitting/initializer.h"
#include "gombf/fitting/landmark_detector.h"
#include "gombf/fitting/landmark_fit.h"
#include "gombf/model/face_model.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/model/model_file.h"
#include "gombf/regression/tracker_file.h"
#include "gombf/tracking/tracker.h"

namespace gombf {

// Wall-clock milliseconds of each part (on its own thread when loaded in parallel) and of the whole.
struct StartupTimes {
  double model_ms = 0;              // ReadFaceModel (0 when the model was given loaded)
  double basis_ms = 0;              // LandmarkBasis
  double tracker_ms = 0;            // ReadTrackerFile
  double model_check_ms = 0;        // CheckTrackerMatchesModel (hashes the model when it was given loaded)
  double fitter_ms = 0;             // LandmarkFitter
  double landmark_detector_ms = 0;  // dlib's shape predictor
  double hog_detector_ms = 0;       // dlib's HOG face detector, decoded for the face search (0 when done before)
  double total_ms = 0;
};

struct TrackingLoadOptions {
  bool parallel = true;  // false: one part after the other on the caller's thread (for the breakdown)
  std::filesystem::path shape_predictor = DefaultShapePredictorPath();
};

// The fitting layer's initializer as a FaceTracker takes it (face search, dlib landmarks, Eq. 10 fit; α
// kept on re-initialization). Re-detections get the last tracked face as a hint: searched near it
// first, turned upright by its roll (fitting/face_search.h).
HintedFrameInitializer MakeDetectorInitializer(std::shared_ptr<FaceInitializer> initializer);
// dlib's shape predictor where the track is (DlibBoxFromLandmarks of the tracked landmarks): the
// calibration's observer (TrackerOptions::calibration). `detector` must outlive it.
LandmarkObserver MakeLandmarkObserver(const LandmarkDetector& detector);

// Not movable: the basis and the fitter point into the model.
class TrackingResources {
 public:
  TrackingResources(const std::filesystem::path& model_path, const std::filesystem::path& tracker_path,
                    const TrackingLoadOptions& options = {});
  // Around a model loaded before, which several resources may share (the Python module's trackers of
  // one gombf.FaceModel): everything else loads as above.
  TrackingResources(std::shared_ptr<const FaceModel> model, const std::filesystem::path& tracker_path,
                    const TrackingLoadOptions& options = {});
  ~TrackingResources();
  TrackingResources(const TrackingResources&) = delete;
  TrackingResources& operator=(const TrackingResources&) = delete;

  // The tracker `gombf track` runs: initialized (and re-initialized) by its own face search, which also
  // serves the track's face checks (TrackerOptions::verify_every). Each tracker has its own search, so
  // trackers of one TrackingResources may run on different threads as long as each stays on one.
  std::unique_ptr<FaceTracker> MakeTracker(const TrackerOptions& options,
                                           const FaceSearchOptions& search_options = {}) const;

  const std::shared_ptr<const FaceModel>& shared_model() const { return model_storage_; }
  // As the model file stores it (unset for a model given already loaded, or an old file without one).
  std::optional<uint64_t> stored_model_fingerprint() const { return model_fingerprint_; }

  StartupTimes times;  // first: the parallel loads started before the model write into it

 private:
  struct ParallelLoads;
  TrackingResources(std::shared_ptr<const FaceModel> model, const std::filesystem::path* model_path,
                    const std::filesystem::path& tracker_path, const TrackingLoadOptions& options);
  std::unique_ptr<ParallelLoads> loads_;  // running while dlib's predictor builds; done when construction ends
  std::unique_ptr<LandmarkDetector> landmark_detector_storage_;  // built while the others load
  std::optional<uint64_t> model_fingerprint_;                    // as stored in the model file (set when it is read)
  std::shared_ptr<const FaceModel> model_storage_;

 public:
  const FaceModel& model;
  LandmarkBasis basis;
  TrainedTracker trained;
  std::unique_ptr<LandmarkFitter> fitter;
  std::unique_ptr<LandmarkDetector> landmark_detector;
};

}  // namespace gombf
