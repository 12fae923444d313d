#include "gombf/regression/cascade.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/regression/cascade_sizes.h"
#include "gombf/regression/cascade_trainer.h"
#include "testing/procedural_faces.h"
#include "gombf/regression/tracker_file.h"
#include "gombf/regression/training_pairs.h"
#include "test_support.h"

namespace gombf {
namespace {

CascadeOptions SmallOptions(RegressorKind kind, int stages) {
  // The sizes as one table in two lines.
  // clang-format off
  CascadeOptions options = CascadeWithSizes(
      {.stages = stages, .ferns_per_modality = 12, .ferns = 48, .depth = 4, .features = 200,
       .expression_starts = 8, .rotation_starts = 4, .translation_starts = 4}, kind);
  // clang-format on
  options.seed = 5;
  options.threads = 2;
  return options;
}

struct Data {
  FaceModel model = testing::ProceduralFaceModel();
  testing::ProceduralSet train = testing::MakeProceduralSet(model, 48, 21, 128, 128, "train");
  testing::ProceduralSet validation = testing::MakeProceduralSet(model, 16, 22, 128, 128, "validation");
  LabelledImages TrainImages() const { return {&train.set, train.grey}; }
  LabelledImages ValidationImages() const { return {&validation.set, validation.grey}; }
};

const Data& TestData() {
  static const Data data;
  return data;
}

struct Trained {
  TrainedTracker tracker;
  std::vector<StageLog> logs;
};

Trained Train(const CascadeOptions& options, const TrainedTracker* resume = nullptr, int stop_after = -1,
              const std::filesystem::path& checkpoint = {}) {
  const Data& data = TestData();
  Trained result;
  CascadeTrainerOptions trainer;
  trainer.cascade = options;
  trainer.checkpoint = checkpoint;
  trainer.on_stage = [&](const StageLog& log) { result.logs.push_back(log); };
  int stages_seen = 0;
  trainer.should_stop = [&] { return stop_after >= 0 && stages_seen++ >= stop_after; };
  const LabelledImages train = data.TrainImages(), validation = data.ValidationImages();
  result.tracker = TrainCascade(data.model, train, &validation, trainer, resume);
  return result;
}

const Trained& GombfTracker() {
  static const Trained trained = Train(SmallOptions(RegressorKind::kGombf, 4));
  return trained;
}

TEST(Cascade, TrainingLowersTheLandmarkErrorStageByStage) {
  const Trained& trained = GombfTracker();
  ASSERT_EQ(trained.logs.size(), 5u);  // the starts, then 4 stages
  for (size_t s = 1; s < trained.logs.size(); ++s) {
    EXPECT_LT(trained.logs[s].training.landmark_error_mean, trained.logs[s - 1].training.landmark_error_mean)
        << "stage " << s;
    ASSERT_TRUE(trained.logs[s].validation.has_value());
  }
  const auto& first = trained.logs.front();
  const auto& last = trained.logs.back();
  EXPECT_LT(last.training.landmark_error_mean, 0.6 * first.training.landmark_error_mean);
  EXPECT_LT(last.validation->landmark_error_mean, 0.8 * first.validation->landmark_error_mean);
  // Every modality's parameter error shrinks on the training pairs (D starts at 0, truth ~0.4 px).
  for (int k = 0; k < 3; ++k) EXPECT_LT(last.training.rmse[k], first.training.rmse[k]) << "modality " << k;
  EXPECT_TRUE(trained.tracker.complete());
  EXPECT_EQ(trained.tracker.cascade.num_stages(), 4);
  EXPECT_EQ(trained.tracker.training_expressions.cols(), 48);
}

TEST(Cascade, EsrTrainsThroughTheSameCascade) {
  const Trained trained = Train(SmallOptions(RegressorKind::kEsr, 2));
  ASSERT_EQ(trained.logs.size(), 3u);
  EXPECT_LT(trained.logs[2].training.landmark_error_mean, trained.logs[0].training.landmark_error_mean);
}

TEST(Cascade, SameSeedGivesTheSameFileWithOneOrTwoThreads) {
  CascadeOptions options = SmallOptions(RegressorKind::kGombf, 2);
  options.threads = 1;
  const auto one = EncodeTrackerFile(Train(options).tracker);
  options.threads = 2;
  const auto two = EncodeTrackerFile(Train(options).tracker);
  EXPECT_TRUE(one == two) << "tracker files differ between 1 and 2 threads";
  options.seed = 6;
  EXPECT_FALSE(EncodeTrackerFile(Train(options).tracker) == two);
}

TEST(Cascade, PredictMatchesTrainingAndSurvivesSaveLoad) {
  const Data& data = TestData();
  const TrainedTracker& tracker = GombfTracker().tracker;
  const auto path = testing::ScratchDir("cascade_save_load") / "tracker.gmbf";
  WriteTrackerFile(path, tracker);
  const TrainedTracker loaded = ReadTrackerFile(path, data.model);
  EXPECT_TRUE(loaded.complete());
  EXPECT_EQ(loaded.training_expressions, tracker.training_expressions);
  EXPECT_EQ(loaded.expression_names, data.model.expression_names);
  const LandmarkBasis basis(data.model);
  CascadeRegressor::Workspace workspace;
  double sum_before = 0, sum_after = 0;
  for (int i = 0; i < 8; ++i) {
    const TrainingSample& sample = data.validation.set.samples[i];
    const PersonalizedLandmarkBasis personal(basis, sample.identity);
    const PinholeCamera camera = sample.camera;
    MotionVector start = TruthMotion(sample);
    start.displacement_px().setZero();
    start.rotation()[0] += Radians(8.0);
    start.translation_cm()[0] += 0.8;
    LandmarkSelection a{}, b{};
    const MotionVector p = tracker.cascade.Predict(data.validation.grey[i], personal, camera, start, &a, &workspace);
    const MotionVector q = loaded.cascade.Predict(data.validation.grey[i], personal, camera, start, &b);
    EXPECT_EQ(p.flat(), q.flat());
    EXPECT_EQ(a, b);
    // The cascade's landmark composition is the projection layer's.
    LandmarkSelection reference{};
    const Landmarks2D expected = ProjectLandmarks(personal, p, camera, &reference, true);
    // (single-precision model points: agreement far below a pixel)
    EXPECT_LT(
        (tracker.cascade.CurrentLandmarks(personal, camera, p.flat(), workspace) - expected).cwiseAbs().maxCoeff(),
        1e-3);
    EXPECT_EQ(a, reference);
    sum_before += NormalizedLandmarkError(ProjectLandmarks(personal, start, camera, nullptr), sample.landmarks_px);
    sum_after += NormalizedLandmarkError(expected, sample.landmarks_px);
  }
  // Prediction moves the faces toward the truth (a 4-stage toy cascade: on average, not every face).
  EXPECT_LT(sum_after, 0.7 * sum_before);
}

// `count` starts as the tracker makes them: the sample's true pose, D = 0, the first training expressions.
std::vector<MotionVector> StartsAtThePose(const TrainingSample& sample, const TrainedTracker& tracker, int count) {
  std::vector<MotionVector> starts;
  for (int k = 0; k < count; ++k) {
    MotionVector start = TruthMotion(sample);
    start.displacement_px().setZero();
    start.expression() = tracker.training_expressions.col(k);
    starts.push_back(start);
  }
  return starts;
}

TEST(Cascade, PredictManyIsTheMeanOfPredict) {
  const Data& data = TestData();
  const TrainedTracker& tracker = GombfTracker().tracker;
  const LandmarkBasis basis(data.model);
  const TrainingSample& sample = data.validation.set.samples[0];
  const PersonalizedLandmarkBasis personal(basis, sample.identity);
  const PinholeCamera camera = sample.camera;
  const std::vector<MotionVector> starts = StartsAtThePose(sample, tracker, 9);
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(starts[0].flat().size());
  for (const auto& start : starts)
    mean += tracker.cascade.Predict(data.validation.grey[0], personal, camera, start, nullptr).flat();
  mean /= starts.size();
  LandmarkSelection selection{};
  const MotionVector many = tracker.cascade.PredictMany(data.validation.grey[0], personal, camera, starts, &selection);
  EXPECT_LT((many.flat() - mean).cwiseAbs().maxCoeff(), 1e-12);
  // In parallel: the same mean bit for bit, and each start's own result.
  std::vector<MotionVector> each;
  std::vector<Landmarks2D> each_landmarks;
  CascadeRegressor::Workspace workspace;
  const MotionVector parallel = tracker.cascade.PredictMany(data.validation.grey[0], personal, camera, starts, nullptr,
                                                            &workspace, &each, 2, &each_landmarks);
  EXPECT_EQ(parallel.flat(), many.flat());
  ASSERT_EQ(each.size(), starts.size());
  ASSERT_EQ(each_landmarks.size(), starts.size());
  for (size_t k = 0; k < starts.size(); ++k) {
    EXPECT_EQ(each[k].flat(),
              tracker.cascade.Predict(data.validation.grey[0], personal, camera, starts[k], nullptr).flat());
    EXPECT_EQ(each_landmarks[k], tracker.cascade.CurrentLandmarks(personal, camera, each[k].flat(), workspace));
  }
}

// Merged starts (TrackerOptions::merge_starts_after) split the cascade: the first stages for every start,
// the rest for one state. Each part must be exactly the corresponding stages of the whole.
TEST(Cascade, StagesRunInTwoPartsGiveTheWholeCascadesResult) {
  const Data& data = TestData();
  const TrainedTracker& tracker = GombfTracker().tracker;
  ASSERT_GE(tracker.cascade.num_stages(), 3);
  const LandmarkBasis basis(data.model);
  const TrainingSample& sample = data.validation.set.samples[1];
  const PersonalizedLandmarkBasis personal(basis, sample.identity);
  const cv::Mat& grey = data.validation.grey[1];
  const std::vector<MotionVector> starts = StartsAtThePose(sample, tracker, 6);
  const CascadeRegressor& cascade = tracker.cascade;
  for (int split : {1, 2}) {
    const MotionVector part = cascade.Predict(grey, personal, sample.camera, starts[0], nullptr, nullptr, split);
    EXPECT_NE(part.flat(), starts[0].flat());
    const MotionVector rest = cascade.Predict(grey, personal, sample.camera, part, nullptr, nullptr, -1, split);
    EXPECT_EQ(rest.flat(), cascade.Predict(grey, personal, sample.camera, starts[0], nullptr).flat());
    // PredictMany stopped after `split` stages: each start's part-way result, and their mean.
    std::vector<MotionVector> each;
    std::vector<Landmarks2D> each_landmarks;
    CascadeRegressor::Workspace workspace;
    const MotionVector mean = cascade.PredictMany(grey, personal, sample.camera, starts, nullptr, &workspace, &each, 1,
                                                  &each_landmarks, split);
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(mean.flat().size());
    for (size_t k = 0; k < starts.size(); ++k) {
      const MotionVector expected = cascade.Predict(grey, personal, sample.camera, starts[k], nullptr, nullptr, split);
      EXPECT_EQ(each[k].flat(), expected.flat()) << "start " << k << ", split " << split;
      EXPECT_EQ(each_landmarks[k], cascade.CurrentLandmarks(personal, sample.camera, expected.flat(), workspace));
      sum += expected.flat();
    }
    EXPECT_LT((mean.flat() - sum / starts.size()).cwiseAbs().maxCoeff(), 1e-12);
    // And the rest of the stages for the part-way results: each start's whole-cascade result.
    std::vector<MotionVector> finished;
    cascade.PredictMany(grey, personal, sample.camera, each, nullptr, &workspace, &finished, 1, nullptr, -1, split);
    for (size_t k = 0; k < starts.size(); ++k)
      EXPECT_EQ(finished[k].flat(), cascade.Predict(grey, personal, sample.camera, starts[k], nullptr).flat());
  }
  EXPECT_THROW(cascade.Predict(grey, personal, sample.camera, starts[0], nullptr, nullptr, -1, -1), Error);
}

TEST(Cascade, ResumeFromACheckpointGivesTheUninterruptedResult) {
  const CascadeOptions options = SmallOptions(RegressorKind::kGombf, 3);
  const auto checkpoint = testing::ScratchDir("cascade_resume") / "partial.gmbf";
  const Trained stopped = Train(options, nullptr, 2, checkpoint);  // stops after 2 of 3 stages
  ASSERT_EQ(stopped.tracker.cascade.num_stages(), 2);
  const TrainedTracker partial = ReadTrackerFile(checkpoint, TestData().model);
  EXPECT_FALSE(partial.complete());
  EXPECT_EQ(partial.cascade.num_stages(), 2);
  const Trained resumed = Train(options, &partial);
  const Trained straight = Train(options);
  EXPECT_TRUE(EncodeTrackerFile(resumed.tracker) == EncodeTrackerFile(straight.tracker));
  ASSERT_EQ(resumed.logs.size(), straight.logs.size());
  EXPECT_EQ(resumed.logs.back().training.landmark_error_mean, straight.logs.back().training.landmark_error_mean);
  // Other options than the checkpoint's are refused.
  CascadeOptions other = options;
  other.num_features = 150;
  try {
    Train(other, &partial);
    FAIL() << "resumed with other options";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
}

TEST(Cascade, ChoosesTheRidgeLambdaOfEveryStageOnTheValidationPairs) {
  CascadeOptions options = SmallOptions(RegressorKind::kGombf, 2);
  options.stage.ridge_lambda_candidates = {0.01, 1.0, 100.0};
  const Trained trained = Train(options);
  const TrainedTracker& tracker = trained.tracker;
  ASSERT_EQ(tracker.training.stage_ridge_lambdas.size(), 2u);
  ASSERT_EQ(trained.logs.size(), 3u);  // the starts and two stages
  for (int s = 0; s < 2; ++s) {
    SCOPED_TRACE(s + 1);
    const StageTrainingReport& report = trained.logs[s + 1].report;
    ASSERT_EQ(report.validation_error_per_lambda.size(), 3u);
    // The candidates are judged by the validation pairs' landmark error after the stage: the chosen
    // one's score is the error the log measures once the stage is applied.
    ASSERT_EQ(report.validation_score_per_lambda.size(), 3u);
    const auto best =
        std::min_element(report.validation_score_per_lambda.begin(), report.validation_score_per_lambda.end());
    EXPECT_EQ(report.ridge_lambda,
              options.stage.ridge_lambda_candidates[best - report.validation_score_per_lambda.begin()]);
    EXPECT_EQ(tracker.training.stage_ridge_lambdas[s], report.ridge_lambda);
    ASSERT_TRUE(trained.logs[s + 1].validation.has_value());
    EXPECT_EQ(*best, trained.logs[s + 1].validation->landmark_error_mean);
    EXPECT_GT(report.validation_error_before_global, 0.0);
  }
  // The candidates and the chosen λ survive the file.
  const TrainedTracker loaded = DecodeTrackerFile(EncodeTrackerFile(tracker), "chosen.gmbf");
  EXPECT_EQ(loaded.cascade.options().stage.ridge_lambda_candidates, options.stage.ridge_lambda_candidates);
  EXPECT_EQ(loaded.training.stage_ridge_lambdas, tracker.training.stage_ridge_lambdas);
  EXPECT_EQ(EncodeTrackerFile(loaded), EncodeTrackerFile(tracker));

  // Without validation data there is nothing to choose on.
  const Data& data = TestData();
  CascadeTrainerOptions trainer;
  trainer.cascade = options;
  const LabelledImages train = data.TrainImages();
  try {
    TrainCascade(data.model, train, nullptr, trainer);
    FAIL() << "chose λ without validation data";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs validation data (--validation)"), std::string::npos) << e.what();
  }
}

TEST(TrackerFile, ReadsVersionOneFiles) {
  // A version 1 file is a version 4 file without the λ candidates, the v3 flags (OPTS: u8 re-fit,
  // u8 scale-free targets, f64 expression-start pose share) and the v4 λ of D (f64), and without the
  // stages' λ and the pixel origin (TRST).
  const TrainedTracker& tracker = GombfTracker().tracker;
  const std::vector<uint8_t> bytes = EncodeTrackerFile(tracker);
  Container container = DecodeContainer(bytes, kTrackerMagic, kTrackerVersion, kTrackerVersion, "v4.gmbf");
  container.version = 1;
  for (ContainerSection& section : container.sections) {
    if (section.tag == "OPTS") section.bytes.resize(section.bytes.size() - 8 - 10 - 8);
    if (section.tag == "TRST")
      section.bytes.resize(section.bytes.size() - 8 - 8 * tracker.training.stage_ridge_lambdas.size() - 8);
  }
  const TrainedTracker old = DecodeTrackerFile(EncodeContainer(container), "v1.gmbf");
  EXPECT_TRUE(old.cascade.options().stage.ridge_lambda_candidates.empty());
  EXPECT_EQ(old.training.stage_ridge_lambdas,
            std::vector<double>(tracker.cascade.num_stages(), tracker.cascade.options().stage.ridge_lambda));
  // What older formats could not say reads as what they did: re-fitted, pixel targets, exact-pose
  // expression starts, .pts pixel origin.
  EXPECT_TRUE(old.cascade.options().stage.global_refit);
  EXPECT_FALSE(old.cascade.options().scale_free_targets);
  EXPECT_EQ(old.cascade.options().expression_start_pose_fraction, 0.0);
  EXPECT_EQ(old.cascade.options().stage.displacement_ridge_lambda, 0.0);
  EXPECT_EQ(old.training.pixel_origin, 1.0);
  // Re-written and read again, it keeps those meanings (now stored explicitly).
  const TrainedTracker again = DecodeTrackerFile(EncodeTrackerFile(old), "rewritten.gmbf");
  EXPECT_FALSE(again.cascade.options().scale_free_targets);
  EXPECT_EQ(again.training.stage_ridge_lambdas, old.training.stage_ridge_lambdas);
  container.version = kTrackerVersion + 1;
  try {
    DecodeTrackerFile(EncodeContainer(container), "future.gmbf");
    FAIL() << "accepted a future version";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("future.gmbf"), std::string::npos) << e.what();
  }
}

// Every option that changes what training produces survives a save and load (issue: global_refit was
// not stored before format 3).
TEST(TrackerFile, EveryCascadeOptionRoundTrips) {
  // The sizes as one table in two lines.
  // clang-format off
  CascadeOptions options = CascadeWithSizes(
      {.stages = 7, .ferns_per_modality = 7, .ferns = 33, .depth = 4, .features = 321,
       .expression_starts = 11, .rotation_starts = 5, .translation_starts = 6});
  // clang-format on
  options.stage.shrinkage = 123.5;
  options.stage.ridge_lambda = 2.5;
  options.stage.global_refit = false;
  options.stage.leaf_precision = LeafPrecision::kInt8;
  options.feature_radius = 0.3;
  options.rotation_sigma_deg = 7.5;
  options.translation_sigma_cm = 1.75;
  options.translation_depth_sigma_fraction = 0.07;
  options.expression_start_pose_fraction = 0.25;
  options.scale_free_targets = false;
  options.seed = 99;
  ByteWriter writer;
  options.Serialize(writer, kTrackerVersion);
  ByteReader reader(writer.bytes(), "options");
  const CascadeOptions read = CascadeOptions::Deserialize(reader, kTrackerVersion);
  reader.ExpectEnd();
  ByteWriter again;
  read.Serialize(again, kTrackerVersion);
  EXPECT_EQ(again.bytes(), writer.bytes());
  EXPECT_FALSE(read.stage.global_refit);
  EXPECT_FALSE(read.scale_free_targets);
  EXPECT_EQ(read.expression_start_pose_fraction, 0.25);
  EXPECT_EQ(read.stage.leaf_precision, LeafPrecision::kInt8);
  EXPECT_EQ(read.translation_depth_sigma_fraction, 0.07);
  EXPECT_EQ(read.seed, 99u);
  // D's own λ (GoMBF with the global step only) survives too.
  CascadeOptions refitted = options;
  refitted.stage.global_refit = true;
  refitted.stage.displacement_ridge_lambda = 7.5;
  ByteWriter refitted_bytes;
  refitted.Serialize(refitted_bytes, kTrackerVersion);
  ByteReader refitted_reader(refitted_bytes.bytes(), "options");
  EXPECT_EQ(CascadeOptions::Deserialize(refitted_reader, kTrackerVersion).stage.displacement_ridge_lambda, 7.5);
  // Each flag on its own changes the bytes (so --resume sees a change of it).
  for (int flag = 0; flag < 3; ++flag) {
    CascadeOptions changed = options;
    if (flag == 0)
      changed.stage.global_refit = true;
    else if (flag == 1)
      changed.scale_free_targets = true;
    else
      changed.stage.displacement_ridge_lambda = 10;
    ByteWriter other;
    changed.Serialize(other, kTrackerVersion);
    EXPECT_NE(other.bytes(), writer.bytes()) << flag;
  }
}

TEST(TrackerFile, CorruptedTruncatedOrMismatchedFilesAreRejected) {
  const Data& data = TestData();
  const std::vector<uint8_t> bytes = EncodeTrackerFile(GombfTracker().tracker);
  for (size_t position : {size_t(12), bytes.size() / 2, bytes.size() - 5}) {
    std::vector<uint8_t> flipped = bytes;
    flipped[position] ^= 0x10;
    try {
      DecodeTrackerFile(flipped, "flipped.gmbf");
      FAIL() << "accepted a bit flip at " << position;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("flipped.gmbf"), std::string::npos) << e.what();
    }
  }
  for (size_t keep : {size_t(0), size_t(7), bytes.size() / 3, bytes.size() - 1}) {
    const std::vector<uint8_t> truncated(bytes.begin(), bytes.begin() + keep);
    try {
      DecodeTrackerFile(truncated, "truncated.gmbf");
      FAIL() << "accepted a file truncated to " << keep << " bytes";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("truncated.gmbf"), std::string::npos) << e.what();
    }
  }
  // Another face model: the message names both fingerprints.
  FaceModel other = data.model;
  other.neutral_vertices(1, 0) += 0.5f;
  const TrainedTracker tracker = DecodeTrackerFile(bytes, "ok.gmbf");
  try {
    CheckTrackerMatchesModel(tracker, other, "ok.gmbf");
    FAIL() << "accepted another face model";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(fmt::format("{:016x}", data.model.Fingerprint())), std::string::npos) << message;
    EXPECT_NE(message.find(fmt::format("{:016x}", other.Fingerprint())), std::string::npos) << message;
  }
  EXPECT_NO_THROW(CheckTrackerMatchesModel(tracker, data.model, "ok.gmbf"));
}

// Found by tracker_file_fuzz (UBSan): two start counts from a file near INT_MAX overflowed their sum.
TEST(CascadeOptions, HugeStartCountsAreRefusedWithoutOverflow) {
  CascadeOptions options;
  options.random_expression_starts = 1191182339;
  options.random_rotation_starts = 1178750287;
  options.random_translation_starts = 0;
  try {
    options.Validate();
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cascade options: starts per image 1191182339+1178750287+0 (each >= 0, total 1..10000)");
  }
}

}  // namespace
}  // namespace gombf
