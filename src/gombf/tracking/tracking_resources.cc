#include "gombf/tracking/tracking_resources.h"

#include <spdlog/spdlog.h>

#include <future>

#include "gombf/core/stopwatch.h"
#include "gombf/fitting/hog_face_detector.h"

namespace gombf {

namespace {

template <typename F>
auto Timed(double& ms, F&& f) {
  const Stopwatch clock;
  auto result = f();
  ms = clock.WallMilliseconds();
  return result;
}

}  // namespace

HintedFrameInitializer MakeDetectorInitializer(std::shared_ptr<FaceInitializer> initializer) {
  return [initializer](const cv::Mat& bgr, const cv::Mat& grey, const PinholeCamera& camera,
                       const Eigen::VectorXd* identity, int64_t,
                       const FaceSearchHint* hint) -> std::optional<Initialization> {
    std::optional<FaceInitialization> found = initializer->TryInitialize(grey, &camera, identity, hint);
    if (!found) return std::nullopt;
    return Initialization{.fit = std::move(found->fit),
                          .detected_px = found->detection.landmarks_px,
                          .face_box = found->detection.haar_box};
  };
}

// The parts that do not need each other, started first. dlib's predictor is built on the caller's thread
// and the tracker and HOG detector on worker threads: its ~240,000 small allocations, made on a worker, grew that
// thread's malloc arena a page at a time (an mprotect each, every one stalling the other threads' page faults), so the
// parallel load took as long as the sequential one. A std::async future's destructor blocks, so no thread outlives a
// failed load, whichever part throws.
struct TrackingResources::ParallelLoads {
  Stopwatch clock;  // started with the loads
  std::future<int> hog;
  std::future<TrainedTracker> tracker;

  ParallelLoads(const std::filesystem::path& tracker_path, const TrackingLoadOptions& options, StartupTimes& times) {
    const auto policy = options.parallel ? std::launch::async : std::launch::deferred;
    tracker = std::async(policy, [&times, &tracker_path] {
      return Timed(times.tracker_ms, [&] { return ReadTrackerFile(tracker_path); });
    });
    // The face search's HOG detector (made later, per search options) copies this process-wide one.
    hog = std::async(policy, [&times] {
      return Timed(times.hog_detector_ms, [] {
        PrepareHogFaceDetector();
        return 0;
      });
    });
  }
};

TrackingResources::TrackingResources(const std::filesystem::path& model_path, const std::filesystem::path& tracker_path,
                                     const TrackingLoadOptions& options)
    : TrackingResources(nullptr, &model_path, tracker_path, options) {}

TrackingResources::TrackingResources(std::shared_ptr<const FaceModel> model, const std::filesystem::path& tracker_path,
                                     const TrackingLoadOptions& options)
    : TrackingResources(std::move(model), nullptr, tracker_path, options) {}

// `model_path` is read when `loaded_model` is null. dlib's predictor and then the model are built on this
// thread while the loads in `loads_` run: read right after the predictor's build, the model reuses the
// 66 MB that build freed instead of faulting in fresh pages (model 50 -> 22 ms; the whole start-up 6-14%
// faster than reading it on a worker, in an A/B on a loaded 2-core machine). Every future is waited for
// before the constructor returns.
TrackingResources::TrackingResources(std::shared_ptr<const FaceModel> loaded_model,
                                     const std::filesystem::path* model_path, const std::filesystem::path& tracker_path,
                                     const TrackingLoadOptions& options)
    : loads_(std::make_unique<ParallelLoads>(tracker_path, options, times)),
      landmark_detector_storage_(Timed(times.landmark_detector_ms,
                                       [&] { return std::make_unique<LandmarkDetector>(options.shape_predictor); })),
      model_storage_(loaded_model ? std::move(loaded_model)
                                  : Timed(times.model_ms,
                                          [&] {
                                            uint64_t fingerprint = 0;
                                            auto read = std::make_shared<const FaceModel>(
                                                ReadFaceModel(*model_path, &fingerprint));
                                            model_fingerprint_ = fingerprint;
                                            return read;
                                          })),
      model(*model_storage_) {
  basis = Timed(times.basis_ms, [&] { return LandmarkBasis(model); });
  fitter = Timed(times.fitter_ms, [&] { return std::make_unique<LandmarkFitter>(model, basis); });
  trained = loads_->tracker.get();
  Timed(times.model_check_ms, [&] {
    CheckTrackerMatchesModel(trained, model, tracker_path.string(), model_fingerprint_);
    return 0;
  });
  if (!trained.complete())
    spdlog::warn("{} is a checkpoint with {} of {} stages; tracking with what it has", tracker_path.string(),
                 trained.cascade.num_stages(), trained.training.stages_planned);
  landmark_detector = std::move(landmark_detector_storage_);
  loads_->hog.get();
  times.total_ms = loads_->clock.WallMilliseconds();
  loads_.reset();
}

TrackingResources::~TrackingResources() = default;

std::unique_ptr<FaceTracker> TrackingResources::MakeTracker(const TrackerOptions& options,
                                                            const FaceSearchOptions& search_options) const {
  auto search = std::make_shared<FaceInitializer>(*fitter, *landmark_detector, search_options);
  auto tracker =
      std::make_unique<FaceTracker>(model, basis, trained, MakeDetectorInitializer(search), options, fitter.get());
  tracker->SetVerifier(
      [search](const cv::Mat& grey, const FaceSearchHint& hint) { return search->FaceNearHint(grey, hint); });
  tracker->SetLandmarkObserver(MakeLandmarkObserver(*landmark_detector));
  return tracker;
}

LandmarkObserver MakeLandmarkObserver(const LandmarkDetector& detector) {
  return [&detector](const cv::Mat& image, const Landmarks2D& near_px) -> std::optional<Landmarks2D> {
    if (!near_px.allFinite()) return std::nullopt;
    return detector.Detect(image, DlibBoxFromLandmarks(near_px));
  };
}

}  // namespace gombf
