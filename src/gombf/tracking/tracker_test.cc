#include "gombf/tracking/tracker.h"

#include <gtest/gtest.h>

#include <chrono>

#include "gombf/core/error.h"
#include "gombf/geometry/rotation.h"
#include "testing/procedural_faces.h"
#include "testing/procedural_video.h"

namespace gombf {
namespace {

struct Fixture {
  FaceModel model = testing::ProceduralFaceModel();
  LandmarkBasis basis{model};
  TrainedTracker trained = testing::TrainTinyProceduralTracker(model);
  LandmarkFitter fitter{model, basis};
};

const Fixture& Shared() {
  static const Fixture fixture;
  return fixture;
}

struct TrackRun {
  std::vector<FrameResult> results;
  TrackingSummary summary;
  TrackingSummary mirrored_summary;  // TrackerOptions::mirror_track's tracker
};

TrackRun TrackVideo(const testing::ProceduralVideo& video, TrackerOptions options = {}) {
  const Fixture& f = Shared();
  FaceTracker tracker(f.model, f.basis, f.trained,
                      testing::GroundTruthInitializer(video, f.fitter, f.trained.training.pixel_origin), options);
  TrackRun run;
  for (int i = 0; i < static_cast<int>(video.frames_bgr.size()); ++i)
    run.results.push_back(tracker.Track(video.frames_bgr[i], 40.0 * i));
  run.summary = tracker.summary();
  if (tracker.mirrored_track()) run.mirrored_summary = tracker.mirrored_track()->summary();
  return run;
}

TEST(FaceTracker, TracksASmoothProceduralVideoAfterOneInitialization) {
  const Fixture& f = Shared();
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 40, 192, 192, 3);
  const TrackRun run = TrackVideo(video);
  ASSERT_EQ(run.results.size(), 40u);
  EXPECT_EQ(run.summary.tracked, 40);
  EXPECT_EQ(run.summary.detection_attempts, 1);
  EXPECT_EQ(run.summary.reinitializations, 0);
  EXPECT_EQ(run.results[0].source, ResultOrigin::kInitialized);
  double error_sum = 0, rotation_sum = 0, expression_sum = 0;
  for (int i = 1; i < 40; ++i) {
    const FrameResult& r = run.results[i];
    ASSERT_TRUE(r.success) << "frame " << i + 1 << ": " << r.failure_reason;
    EXPECT_EQ(r.frame_number, i + 1);
    EXPECT_EQ(r.source, ResultOrigin::kTracked);
    EXPECT_GE(r.confidence, 0.3);
    error_sum += NormalizedLandmarkError(r.landmarks_px, video.truth_landmarks[i]);
    rotation_sum += Degrees(RotationAngleBetween(r.motion.R_cam_from_model(), video.truth[i].R_cam_from_model()));
    expression_sum += (r.motion.expression() - video.truth[i].expression()).cwiseAbs().mean();
  }
  const double mean_error = error_sum / 39, mean_rotation = rotation_sum / 39, mean_expression = expression_sum / 39;
  RecordProperty("mean_expression_error", std::to_string(mean_expression));
  RecordProperty("mean_landmark_error", std::to_string(mean_error));
  RecordProperty("mean_rotation_error_deg", std::to_string(mean_rotation));
  EXPECT_LT(mean_error, 0.08);
  EXPECT_LT(mean_rotation, 6.0);
  // The truth is 0.5 + 0.45·sin(…): answering a constant 0.5 would be 0.29 off on average. Measured
  // 0.17 with this tiny tracker (60 procedural images; blinks and brows barely change its pixels).
  EXPECT_LT(mean_expression, 0.22);
}

TEST(FaceTracker, AFaceThatLeavesIsMarkedLostAndReinitializedWhenItReturns) {
  const Fixture& f = Shared();
  const auto hidden = [](int i) { return i >= 15 && i < 27; };
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 40, 192, 192, 4, hidden);
  TrackerOptions options;
  options.redetect_interval = 4;
  options.redetect_max_interval = 4;  // no back-off: every 4 frames
  const TrackRun run = TrackVideo(video, options);
  for (int i = 0; i < 15; ++i) EXPECT_TRUE(run.results[i].success) << "frame " << i + 1;
  // The face is gone on frames 16–27: at most the first of them may still pass before the loss shows.
  for (int i = 16; i < 27; ++i) {
    EXPECT_FALSE(run.results[i].success) << "frame " << i + 1;
    EXPECT_EQ(run.results[i].motion.flat().size(), 0) << "a failed frame must carry no values";
  }
  // Back on frame 28: found again at the next re-detection (every 4 frames), then tracked.
  int first_back = -1;
  for (int i = 27; i < 40; ++i)
    if (run.results[i].success) {
      first_back = i;
      break;
    }
  ASSERT_GE(first_back, 27);
  EXPECT_LE(first_back, 27 + options.redetect_interval);
  EXPECT_EQ(run.results[first_back].source, ResultOrigin::kInitialized);
  for (int i = first_back; i < 40; ++i) EXPECT_TRUE(run.results[i].success) << "frame " << i + 1;
  EXPECT_GE(run.summary.reinitializations, 1);
  EXPECT_GE(run.summary.losses, 1);
  // While lost, the initializer ran at most every 4 frames.
  EXPECT_LE(run.summary.detection_attempts, 1 + 1 + (27 - 15) / 4 + 2);
}

TEST(FaceTracker, AVideoWithoutAFaceHasNoTrackedFrame) {
  const Fixture& f = Shared();
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 20, 160, 120, 5, [](int) { return true; });
  TrackerOptions options;
  options.redetect_interval = 5;
  options.redetect_max_interval = 5;  // no back-off
  const TrackRun run = TrackVideo(video, options);
  for (const auto& r : run.results) {
    EXPECT_FALSE(r.success);
    EXPECT_EQ(r.source, ResultOrigin::kNone);
    EXPECT_FALSE(r.failure_reason.empty());
  }
  EXPECT_EQ(run.summary.tracked, 0);
  EXPECT_EQ(run.summary.detection_attempts, 4);  // frames 1, 6, 11, 16
}

TEST(FaceTracker, ReDetectionBacksOffWhileTheFaceStaysLost) {
  const Fixture& f = Shared();
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 60, 160, 120, 5, [](int) { return true; });
  TrackerOptions options;
  options.redetect_interval = 5;
  options.redetect_max_interval = 20;
  const TrackRun run = TrackVideo(video, options);
  EXPECT_EQ(run.summary.tracked, 0);
  // Frames 1, 6 (wait 5), 16 (10), 36 (20), 56 (20).
  EXPECT_EQ(run.summary.detection_attempts, 5);
  EXPECT_NE(run.results[6].failure_reason.find("within 9 frames"), std::string::npos) << run.results[6].failure_reason;
}

TEST(FaceTracker, AFalseStartOnTheBackgroundIsDiscardedAndTheRealFaceTracked) {
  const Fixture& f = Shared();
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 40, 256, 192, 6);
  int calls = 0;
  const NumberedFrameInitializer truth = testing::GroundTruthInitializer(video, f.fitter);
  // The first detection is a false positive: a "face" fitted to landmarks on the background.
  const NumberedFrameInitializer fooled = [&](const cv::Mat& bgr, const cv::Mat& grey, const PinholeCamera& camera,
                                              const Eigen::VectorXd* identity,
                                              int64_t frame) -> std::optional<Initialization> {
    if (calls++ > 0) return truth(bgr, grey, camera, identity, frame);
    Landmarks2D wrong = video.truth_landmarks[frame - 1];
    wrong.row(0).array() += wrong.row(0).maxCoeff() > 128 ? -110.0 : 110.0;
    Initialization init;
    init.fit = f.fitter.Fit(wrong, camera);
    init.detected_px = wrong;
    return init;
  };
  TrackerOptions options;
  options.redetect_interval = 3;
  FaceTracker tracker(f.model, f.basis, f.trained, fooled, options);
  std::vector<FrameResult> results;
  for (int i = 0; i < 40; ++i) results.push_back(tracker.Track(video.frames_bgr[i], 40.0 * i));
  EXPECT_EQ(tracker.summary().false_starts, 1);
  EXPECT_GE(calls, 2);
  // From the second detection on, the real face is tracked to the end, and α is the real one.
  int first_real = -1;
  for (int i = 1; i < 40; ++i)
    if (results[i].success && results[i].source == ResultOrigin::kInitialized) {
      first_real = i;
      break;
    }
  ASSERT_GT(first_real, 0);
  EXPECT_LE(first_real, 12);
  for (int i = first_real; i < 40; ++i) {
    ASSERT_TRUE(results[i].success) << "frame " << i + 1 << ": " << results[i].failure_reason;
    EXPECT_LT(NormalizedLandmarkError(results[i].landmarks_px, video.truth_landmarks[i]), 0.1) << "frame " << i + 1;
  }
  EXPECT_EQ(tracker.identity_frames(), std::vector<int64_t>{first_real + 1});
}

TEST(FaceTracker, ReDetectionIsGivenTheLastTrackedFaceAsAHint) {
  const Fixture& f = Shared();
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 30, 256, 192, 6);
  const NumberedFrameInitializer truth = testing::GroundTruthInitializer(video, f.fitter);
  std::vector<std::optional<FaceSearchHint>> hints;
  const HintedFrameInitializer hinted = [&](const cv::Mat& bgr, const cv::Mat& grey, const PinholeCamera& camera,
                                            const Eigen::VectorXd* identity, int64_t frame,
                                            const FaceSearchHint* hint) -> std::optional<Initialization> {
    hints.push_back(hint ? std::optional<FaceSearchHint>(*hint) : std::nullopt);
    return truth(bgr, grey, camera, identity, frame);
  };
  TrackerOptions options;
  options.redetect_interval = 1;
  FaceTracker tracker(f.model, f.basis, f.trained, hinted, options);
  // 15 frames of the face, then frames without it (black) until the tracker has lost it.
  std::vector<FrameResult> results;
  for (int i = 0; i < 15; ++i) results.push_back(tracker.Track(video.frames_bgr[i], 40.0 * i));
  const cv::Mat black(video.frames_bgr[0].size(), video.frames_bgr[0].type(), cv::Scalar(0));
  for (int i = 15; i < 30 && hints.size() < 2; ++i) results.push_back(tracker.Track(black, 40.0 * i));
  ASSERT_GE(hints.size(), 2u) << "the tracker never lost the face on black frames";
  EXPECT_FALSE(hints[0].has_value());  // the first detection searches the whole frame
  ASSERT_TRUE(hints[1].has_value());
  // The hint describes the face of the last frame accepted before the one that lost it.
  int last = static_cast<int>(results.size()) - 2;
  while (last > 0 && !results[last].success) --last;
  const FaceSearchHint expected = FaceSearchHint::FromLandmarks(results[last].landmarks_px);
  EXPECT_LT((hints[1]->centre_px - expected.centre_px).norm(), 1e-9);
  EXPECT_NEAR(hints[1]->eye_distance_px, expected.eye_distance_px, 1e-9);
  EXPECT_NEAR(hints[1]->roll_rad, expected.roll_rad, 1e-12);
}

// A track the face check never confirms is dropped after verify_misses checks of every verify_every
// frames; one it always confirms is tracked as without checks.
TEST(FaceTracker, ATrackWithoutAFaceAtItIsDroppedByTheFaceCheck) {
  const Fixture& f = Shared();
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 24, 256, 192, 6);
  const NumberedFrameInitializer truth = testing::GroundTruthInitializer(video, f.fitter);
  TrackerOptions options;
  options.verify_every = 4;
  options.verify_misses = 2;
  options.redetect_interval = 100;  // no second detection within the video
  options.redetect_max_interval = 100;
  for (bool face_there : {false, true}) {
    FaceTracker tracker(f.model, f.basis, f.trained, truth, options);
    int checks = 0;
    tracker.SetVerifier([&](const cv::Mat&, const FaceSearchHint& hint) {
      ++checks;
      EXPECT_GT(hint.eye_distance_px, 0);
      return face_there;
    });
    std::vector<FrameResult> results;
    for (int i = 0; i < 24; ++i) results.push_back(tracker.Track(video.frames_bgr[i], 40.0 * i));
    // Checks on tracked frames 5, 9, 13, 17, 21 (every 4th since the last initialization).
    EXPECT_EQ(checks, 5);
    EXPECT_EQ(tracker.summary().verification.frames, 5);
    if (face_there) {
      for (const auto& r : results) EXPECT_TRUE(r.success) << r.frame_number << ": " << r.failure_reason;
      EXPECT_EQ(tracker.summary().losses, 0);
    } else {
      // The second miss (frame 9) drops the track; the face is re-detected on that very frame, and the
      // checks start over: the next drop is at frame 17.
      EXPECT_EQ(tracker.summary().losses, 2);
      EXPECT_EQ(results[8].source, ResultOrigin::kInitialized);
      EXPECT_EQ(results[16].source, ResultOrigin::kInitialized);
      EXPECT_EQ(results[7].source, ResultOrigin::kTracked);
    }
  }
}

// The calibration observes the first N tracked frames and then adds the mean detector-minus-tracker
// offset to every later tracked frame, turned with the head; the cascade's own state is not moved by it.
TEST(FaceTracker, LandmarkCalibrationCorrectsLaterFramesByTheObservedOffset) {
  const Fixture& f = Shared();
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 20, 192, 192, 3);
  const TrackRun plain = TrackVideo(video);
  TrackerOptions options;
  options.calibration.frames = 4;
  options.calibration.weight = 0.5;
  options.calibration.max_disagreement = 0.15;
  FaceTracker tracker(f.model, f.basis, f.trained, testing::GroundTruthInitializer(video, f.fitter), options);
  const Eigen::Vector2d offset_px(2.0, -1.0);
  int observed = 0;
  tracker.SetLandmarkObserver([&](const cv::Mat&, const Landmarks2D& near_px) -> std::optional<Landmarks2D> {
    ++observed;
    return Landmarks2D(near_px.colwise() + offset_px);
  });
  std::vector<FrameResult> results;
  for (int i = 0; i < 20; ++i) results.push_back(tracker.Track(video.frames_bgr[i], 40.0 * i));
  EXPECT_EQ(observed, 4);  // tracked frames 2–5; frame 1 is the initialisation
  EXPECT_EQ(tracker.summary().calibration.frames, 4);
  ASSERT_TRUE(tracker.calibration().ready());
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(results[i].success && plain.results[i].success) << i;
    // Motion is untouched: the same regression as without calibration.
    EXPECT_EQ(results[i].motion.flat(), plain.results[i].motion.flat()) << i;
    const Landmarks2D shift = results[i].landmarks_px - plain.results[i].landmarks_px;
    if (i < 4) {  // frame 5 completes the calibration and is the first corrected
      EXPECT_EQ(shift.cwiseAbs().maxCoeff(), 0.0) << "frame " << i + 1 << " is before the calibration is complete";
      continue;
    }
    // Half the offset, turned and scaled by the pose change since the observed frames (a few degrees).
    const Landmarks2D expected = tracker.calibration().Correction(
        results[i].motion.R_cam_from_model(), results[i].motion.translation_cm()[2], tracker.camera().focal_length_px);
    EXPECT_LT((shift - expected).cwiseAbs().maxCoeff(), 1e-9) << i;
    EXPECT_LT((shift.colwise() - 0.5 * offset_px).cwiseAbs().maxCoeff(), 0.3) << i;
  }
}

// With a multi-frame identity fit the calibration waits for the final α: offsets measured against the
// first frame's α would not hold after the joint fit.
TEST(FaceTracker, LandmarkCalibrationStartsOnceTheIdentityIsFinal) {
  const Fixture& f = Shared();
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 12, 192, 192, 3);
  TrackerOptions options;
  options.identity_frames = 3;
  options.calibration.frames = 4;
  FaceTracker tracker(f.model, f.basis, f.trained, testing::GroundTruthInitializer(video, f.fitter), options,
                      &f.fitter);
  std::vector<int64_t> observed_frames;
  tracker.SetLandmarkObserver([&](const cv::Mat&, const Landmarks2D& near_px) -> std::optional<Landmarks2D> {
    EXPECT_TRUE(tracker.identity_final());
    observed_frames.push_back(tracker.summary().frames);
    return near_px;
  });
  for (int i = 0; i < 12; ++i) ASSERT_TRUE(tracker.Track(video.frames_bgr[i], 40.0 * i).success) << i;
  // Frames 1 (the initialisation), 2 and 3 fix α; frame 3 is observed right after its joint fit.
  EXPECT_EQ(observed_frames, (std::vector<int64_t>{3, 4, 5, 6}));
  EXPECT_TRUE(tracker.calibration().ready());
}

// The frame's result leaves out a start that went astray and averages the rest (known answer).
TEST(FaceTracker, MeanOfAgreeingStartsLeavesOutAStrayStart) {
  const int m = 2;
  Landmarks2D shape;
  for (int i = 0; i < kNumLandmarks; ++i) shape.col(i) << 100 + 2 * (i % 17), 100 + 3 * (i / 17);
  shape.col(kRightEyeOuterCorner) << 100, 120;
  shape.col(kLeftEyeOuterCorner) << 160, 120;  // 60 px between the eye corners
  std::vector<MotionVector> results;
  std::vector<Landmarks2D> landmarks;
  for (int k = 0; k < 5; ++k) {
    MotionVector motion(m);
    motion.flat().setConstant(k == 4 ? 100.0 : k);
    results.push_back(motion);
    Landmarks2D moved = shape;
    moved.row(0).array() += k == 4 ? 30.0 : 0.3 * k;  // the last start is half an eye distance away
    landmarks.push_back(moved);
  }
  const MotionVector mean = MeanOfAgreeingStarts(results, landmarks, 0.05);
  EXPECT_DOUBLE_EQ(mean.flat()[0], 1.5);  // (0 + 1 + 2 + 3) / 4
  // A limit wider than the stray start keeps every start: the plain mean.
  EXPECT_DOUBLE_EQ(MeanOfAgreeingStarts(results, landmarks, 1.0).flat()[0], (0 + 1 + 2 + 3 + 100) / 5.0);
  // The starts' shapes lie 0, 0.3, 0.6, 0.9 px and 30 px right of the first: the median shape is the
  // third, so the nearest are 2, then 1 and 3 (a tie, the lower index first), then 0; the stray is last.
  const std::vector<double> distance = DistancesFromMedianShape(landmarks);
  EXPECT_NEAR(distance[4], (30.0 - 0.6) / 60.0, 1e-12);
  EXPECT_EQ(StartsNearestTheMedianShape(landmarks, 4), (std::vector<int>{2, 1, 3, 0}));
  EXPECT_EQ(StartsNearestTheMedianShape(landmarks, 99).size(), 5u);
  EXPECT_EQ(StartsNearestTheMedianShape(landmarks, 0), (std::vector<int>{2}));
  // Merging needs a stage left after it; 0 is the whole cascade.
  EXPECT_EQ(MergedStage(8, 15), 8);
  EXPECT_EQ(MergedStage(0, 15), -1);
  EXPECT_EQ(MergedStage(15, 15), -1);
  EXPECT_EQ(MergedStage(20, 15), -1);
}

// Merged starts: the L starts run the first stage, their agreeing mean the rest. The tiny tracker's
// five stages leave the per-frame result close to the full cascade's and still on the face.
TEST(FaceTracker, MergedStartsTrackTheVideoCloseToTheFullCascade) {
  const Fixture& f = Shared();
  ASSERT_GE(f.trained.cascade.num_stages(), 2);
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 20, 192, 192, 5);
  TrackerOptions options;
  options.merge_starts_after = 0;
  const TrackRun full = TrackVideo(video, options);
  options.merge_starts_after = 1;
  const TrackRun merged = TrackVideo(video, options);
  EXPECT_EQ(merged.summary.tracked, 20);
  double full_error = 0, merged_error = 0;
  bool any_different = false;
  for (int i = 1; i < 20; ++i) {
    ASSERT_TRUE(merged.results[i].success) << "frame " << i + 1 << ": " << merged.results[i].failure_reason;
    full_error += NormalizedLandmarkError(full.results[i].landmarks_px, video.truth_landmarks[i]) / 19;
    merged_error += NormalizedLandmarkError(merged.results[i].landmarks_px, video.truth_landmarks[i]) / 19;
    any_different = any_different || merged.results[i].motion.flat() != full.results[i].motion.flat();
  }
  EXPECT_TRUE(any_different) << "merging after stage 1 of " << f.trained.cascade.num_stages() << " changed nothing";
  EXPECT_LT(merged_error, 0.08);
  EXPECT_LT(merged_error, 1.5 * full_error + 0.005);
  // Several starts on after the merge: also on the face, and not the single mean's result.
  options.starts_after_merge = 4;
  const TrackRun four = TrackVideo(video, options);
  EXPECT_EQ(four.summary.tracked, 20);
  double four_error = 0;
  bool four_different = false;
  for (int i = 1; i < 20; ++i) {
    four_error += NormalizedLandmarkError(four.results[i].landmarks_px, video.truth_landmarks[i]) / 19;
    four_different = four_different || four.results[i].motion.flat() != merged.results[i].motion.flat();
  }
  EXPECT_TRUE(four_different);
  EXPECT_LT(four_error, 1.5 * full_error + 0.005);
  // Merging after the last stage (or beyond it) is the full cascade, bit for bit.
  options.merge_starts_after = f.trained.cascade.num_stages();
  const TrackRun late = TrackVideo(video, options);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(late.results[i].motion.flat(), full.results[i].motion.flat());
}

TEST(FaceTracker, AMirroredTrackAveragesTheReportedLandmarksAndLeavesTheStateAlone) {
  const Fixture& f = Shared();
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 30, 192, 192, 7);
  const TrackRun direct = TrackVideo(video);
  TrackerOptions options;
  options.mirror_track = true;
  options.mirror_starts = 8;
  const TrackRun mirrored = TrackVideo(video, options);
  ASSERT_EQ(direct.summary.tracked, 30);
  EXPECT_EQ(mirrored.summary.tracked, 30);
  // The mirrored track found the flipped face itself and followed it.
  EXPECT_EQ(mirrored.mirrored_summary.detection_attempts, 1);
  EXPECT_EQ(mirrored.mirrored_summary.tracked, 30);
  EXPECT_GE(mirrored.summary.mirror_averaged, 27);
  EXPECT_EQ(mirrored.summary.mirror.frames, 30);
  double direct_error = 0, averaged_error = 0;
  for (int i = 0; i < 30; ++i) {
    const FrameResult &a = direct.results[i], &b = mirrored.results[i];
    ASSERT_TRUE(b.success) << "frame " << i + 1 << ": " << b.failure_reason;
    // The state, pose and expression are the direct track's, bit for bit; only the landmarks move, by half
    // the two tracks' difference, which the gate keeps below mirror_max_disagreement.
    EXPECT_EQ(a.motion.flat(), b.motion.flat()) << "frame " << i + 1;
    const double moved = NormalizedLandmarkError(b.landmarks_px, a.landmarks_px, LandmarkSubset::k68);
    EXPECT_LE(moved, 0.5 * options.mirror_max_disagreement + 1e-9) << "frame " << i + 1;
    if (i > 0) {
      direct_error += NormalizedLandmarkError(a.landmarks_px, video.truth_landmarks[i]) / 29;
      averaged_error += NormalizedLandmarkError(b.landmarks_px, video.truth_landmarks[i]) / 29;
    }
  }
  EXPECT_LT(averaged_error, 0.08);
  EXPECT_LT(averaged_error, direct_error + 0.005);
  bool any_moved = false;
  for (int i = 1; i < 30; ++i)
    any_moved = any_moved || mirrored.results[i].landmarks_px != direct.results[i].landmarks_px;
  EXPECT_TRUE(any_moved);
  // A gate no two tracked frames pass reports the direct track's landmarks unchanged (on the first frame
  // both report the initializer's landmarks, the same points, so their mean is those points too).
  options.mirror_max_disagreement = 1e-12;
  const TrackRun gated = TrackVideo(video, options);
  EXPECT_LE(gated.summary.mirror_averaged, 1);
  for (int i = 0; i < 30; ++i) EXPECT_EQ(gated.results[i].landmarks_px, direct.results[i].landmarks_px);
}

TEST(FaceTracker, AMirroredTrackSearchesOnlyWhileTheDirectTrackReportsAFace) {
  const Fixture& f = Shared();
  const auto video = testing::MakeProceduralVideo(f.model, f.basis, 20, 160, 120, 5, [](int) { return true; });
  TrackerOptions options;
  options.mirror_track = true;
  options.redetect_interval = 5;
  options.redetect_max_interval = 5;
  const TrackRun run = TrackVideo(video, options);
  EXPECT_EQ(run.summary.tracked, 0);
  EXPECT_EQ(run.summary.detection_attempts, 4);
  EXPECT_EQ(run.mirrored_summary.detection_attempts, 0);
  EXPECT_EQ(run.summary.mirror.frames, 0);
}

TEST(FaceTracker, OptionsAndInputsAreValidated) {
  const Fixture& f = Shared();
  TrackerOptions options;
  options.starts = 0;
  EXPECT_THROW(options.Validate(), Error);
  options = {};
  options.confidence_threshold = 1.5;
  EXPECT_THROW(options.Validate(), Error);
  options = {};
  options.velocity_damping = 1.5;
  EXPECT_THROW(options.Validate(), Error);
  options = {};
  options.outlier_start_distance = 0;
  EXPECT_THROW(options.Validate(), Error);
  options = {};
  options.starts_after_merge = 0;
  EXPECT_THROW(options.Validate(), Error);
  // Refused naming the flag the CLI gives the option.
  const auto expect_refused_naming = [](const TrackerOptions& bad, const std::string& flag) {
    try {
      bad.Validate();
      ADD_FAILURE() << flag << ": a bad value passed";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(flag), std::string::npos) << e.what();
    }
  };
  options = {};
  options.merge_starts_after = -1;
  expect_refused_naming(options, "--merge-starts-after");
  options = {};
  options.mirror_starts = -1;
  expect_refused_naming(options, "--mirror-starts");
  options = {};
  options.mirror_max_disagreement = 0;
  EXPECT_THROW(options.Validate(), Error);
  options = {};
  options.identity_frames = 3;  // needs a fitter
  auto none = [](const cv::Mat&, const cv::Mat&, const PinholeCamera&, const Eigen::VectorXd*) {
    return std::optional<Initialization>();
  };
  EXPECT_THROW(FaceTracker(f.model, f.basis, f.trained, FrameInitializer(none), options), Error);
  EXPECT_THROW(FaceTracker(f.model, f.basis, f.trained, FrameInitializer()), Error);
  FaceTracker tracker(f.model, f.basis, f.trained, FrameInitializer(none));
  EXPECT_THROW(tracker.Track(cv::Mat(), 0), Error);
  tracker.Track(cv::Mat(120, 160, CV_8UC3, cv::Scalar(0)), 0);
  try {
    tracker.Track(cv::Mat(100, 160, CV_8UC3, cv::Scalar(0)), 40);
    FAIL() << "a frame of another size must fail";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("160×100"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gombf
