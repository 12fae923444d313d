#include "testing/procedural_video.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "gombf/core/error.h"
#include "gombf/core/landmarks.h"
#include "gombf/core/random.h"
#include "gombf/projection/face_projection.h"
#include "gombf/regression/cascade_sizes.h"
#include "gombf/regression/cascade_trainer.h"
#include "testing/procedural_faces.h"

namespace gombf::testing {

ProceduralVideo MakeProceduralVideo(const FaceModel& model, const LandmarkBasis& basis, int frames, int width,
                                    int height, uint64_t seed, const std::function<bool(int)>& hidden) {
  ProceduralVideo video;
  video.camera = PinholeCamera::Default(width, height);
  Rng rng(seed);
  video.identity = Eigen::VectorXd::Zero(model.num_identities());
  for (int i = 0; i < video.identity.size(); ++i) video.identity[i] = 0.8 * StandardNormal(rng);
  const PersonalizedLandmarkBasis person(basis, video.identity);
  const double phase = UniformDouble(rng, 0, 6.28);
  for (int f = 0; f < frames; ++f) {
    MotionVector motion(model.num_expressions());
    const double s = f + phase * 10;
    // Slow, smooth motion: about 1° and 0.2 cm per frame at most, like a talking head at 25 fps.
    motion.rotation() << Radians(12 * std::sin(s / 10)), Radians(6 * std::sin(s / 13)), Radians(6 * std::sin(s / 8));
    motion.translation_cm() << 2.0 * std::sin(s / 9), 1.0 * std::cos(s / 11), 55 + 4 * std::sin(s / 17);
    for (int e = 0; e < motion.num_expressions(); ++e)
      motion.expression()[e] = std::clamp(0.5 + 0.45 * std::sin(s / (5.0 + 2 * e) + e), 0.0, 1.0);
    const bool visible = !(hidden && hidden(f));
    LandmarkSelection selection = basis.landmark_points();
    const Landmarks2D landmarks = ProjectLandmarks(person, motion, video.camera, &selection);
    const uint64_t noise_seed = SeedForItem(seed, 1, f);
    cv::Mat grey;
    if (visible) {
      grey = DrawProceduralFace(landmarks, width, height, noise_seed);
    } else {
      // The same kind of picture without a face: the procedural noise background alone (a face drawn
      // far outside the image leaves only the background).
      Landmarks2D away = landmarks;
      away.colwise() += Eigen::Vector2d(10.0 * width, 10.0 * height);
      grey = DrawProceduralFace(away, width, height, noise_seed);
    }
    cv::Mat bgr;
    cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
    video.frames_bgr.push_back(bgr);
    video.face_visible.push_back(visible);
    video.truth.push_back(motion);
    video.truth_landmarks.push_back(landmarks);
  }
  return video;
}

TrainedTracker TrainTinyProceduralTracker(const FaceModel& model, int images, int stages, uint64_t seed) {
  const ProceduralSet train = MakeProceduralSet(model, images, seed, 128, 128, "procedural-train");
  CascadeTrainerOptions trainer;
  CascadeOptions& options = trainer.cascade;
  options = CascadeWithSizes({.stages = stages,
                              .ferns_per_modality = 16,
                              .depth = 4,
                              .features = 200,
                              .expression_starts = 10,
                              .rotation_starts = 5,
                              .translation_starts = 5});
  // The tiny procedural tracker's failure-detection tests were calibrated with this λ (on a few hundred
  // pairs a light ridge is what makes the cascade converge within the test's stages).
  options.stage.ridge_lambda = 0.1;
  options.seed = seed;
  const LabelledImages labelled{&train.set, train.grey};
  return TrainCascade(model, labelled, nullptr, trainer);
}

NumberedFrameInitializer GroundTruthInitializer(const ProceduralVideo& video, const LandmarkFitter& fitter,
                                                std::optional<double> mirror_pixel_origin) {
  return [&video, &fitter, mirror_pixel_origin](const cv::Mat&, const cv::Mat& grey, const PinholeCamera& camera,
                                                const Eigen::VectorXd* identity,
                                                int64_t frame_number) -> std::optional<Initialization> {
    const int f = static_cast<int>(frame_number - 1);
    GOMBF_CHECK(f >= 0 && f < static_cast<int>(video.frames_bgr.size()), "test initializer: frame {} of {}", f,
                video.frames_bgr.size());
    if (!video.face_visible[f]) return std::nullopt;
    Initialization init;
    Landmarks2D target = video.truth_landmarks[f];
    if (mirror_pixel_origin) {
      cv::Mat frame_grey, flipped_grey;
      cv::cvtColor(video.frames_bgr[f], frame_grey, cv::COLOR_BGR2GRAY);
      cv::flip(frame_grey, flipped_grey, 1);
      if (cv::norm(grey, flipped_grey, cv::NORM_L1) < cv::norm(grey, frame_grey, cv::NORM_L1))
        target = MirrorLandmarks(target, grey.cols, *mirror_pixel_origin);
    }
    init.fit = identity ? fitter.FitWithIdentity(target, camera, *identity) : fitter.Fit(target, camera);
    init.detected_px = target;
    const Eigen::Vector2d low = target.rowwise().minCoeff(), high = target.rowwise().maxCoeff();
    init.face_box = cv::Rect(cv::Point(static_cast<int>(low.x()), static_cast<int>(low.y())),
                             cv::Point(static_cast<int>(high.x()), static_cast<int>(high.y())));
    return init;
  };
}

}  // namespace gombf::testing
