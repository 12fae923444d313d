#include "gombf/tracking/tracking_resources.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <future>

#include "gombf/fitting/detail/frontal_face_detector.h"

namespace gombf {

namespace {

double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

template <typename F>
auto Timed(double& ms, F&& f) {
  const auto start = std::chrono::steady_clock::now();
  auto result = f();
  ms = MsSince(start);
  return result;
}

}  // namespace

TrackingResources::TrackingResources(const std::filesystem::path& model_path,
                                     const std::filesystem::path& tracker_path, const TrackingLoadOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const auto policy = options.parallel ? std::launch::async : std::launch::deferred;
  // The futures are waited for before any exception leaves the constructor (a std::async future's
  // destructor blocks), so no thread outlives a failed load.
  std::future<std::unique_ptr<LandmarkDetector>> detector = std::async(policy, [&] {
    return Timed(times.landmark_detector_ms,
                 [&] { return std::make_unique<LandmarkDetector>(options.shape_predictor); });
  });
  // The face search's HOG detector (made later, per search options) copies this process-wide one.
  std::future<int> hog = std::async(policy, [&] {
    return Timed(times.hog_detector_ms, [] {
      detail::SharedFrontalFaceDetector();
      return 0;
    });
  });
  std::future<Tracker> tracker =
      std::async(policy, [&] { return Timed(times.tracker_ms, [&] { return ReadTrackerFile(tracker_path); }); });
  model = Timed(times.model_ms, [&] { return ReadFaceModel(model_path); });
  basis = Timed(times.basis_ms, [&] { return LandmarkBasis(model); });
  fitter = Timed(times.fitter_ms, [&] { return std::make_unique<LandmarkFitter>(model, basis); });
  trained = tracker.get();
  Timed(times.model_check_ms, [&] {
    CheckTrackerMatchesModel(trained, model, tracker_path.string());
    return 0;
  });
  if (!trained.complete())
    spdlog::warn("{} is a checkpoint with {} of {} stages; tracking with what it has", tracker_path.string(),
                 trained.cascade.num_stages(), trained.training.stages_planned);
  landmark_detector = detector.get();
  hog.get();
  times.total_ms = MsSince(start);
}

}  // namespace gombf
