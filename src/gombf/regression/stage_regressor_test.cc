#include "gombf/regression/stage_regressor.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "error_message.h"
#include "gombf/regression/synthetic_fern_problem.h"

namespace gombf {
namespace {

using testing::ErrorMessageOf;

SyntheticFernProblem Problem(int samples, uint64_t sample_seed) {
  SyntheticFernProblemOptions options;
  options.samples = samples;
  options.features = 48;
  options.num_expressions = 6;
  options.sample_seed = sample_seed;
  return MakeSyntheticFernProblem(options);
}

// A small-N configuration: shrinkage scaled down with N as ESR's β = 1000 is for ~10^5 samples.
StageOptions SmallOptions(RegressorKind kind) {
  return {.kind = kind,
          .ferns_per_modality = 24,
          .ferns = 96,
          .depth = 4,
          .shrinkage = 20,
          .ridge_lambda = 0.1,
          .leaf_precision = LeafPrecision::kFloat32};
}

// Per-modality RMSE of predictions against targets.
std::array<double, 4> ModalityRmse(const StageRegressor& stage, const SyntheticFernProblem& problem) {
  const Eigen::MatrixXf residual = problem.targets - stage.PredictAll(problem.pixels);
  std::array<double, 4> rmse{};
  for (Modality m : kAllModalities) {
    const auto block = residual.middleCols(problem.layout.offset(m), problem.layout.length(m));
    rmse[static_cast<int>(m)] = std::sqrt(block.cast<double>().squaredNorm() / block.size());
  }
  return rmse;
}

std::array<double, 4> ModalityRms(const SyntheticFernProblem& problem) {
  std::array<double, 4> rms{};
  for (Modality m : kAllModalities) {
    const auto block = problem.targets.middleCols(problem.layout.offset(m), problem.layout.length(m));
    rms[static_cast<int>(m)] = std::sqrt(block.cast<double>().squaredNorm() / block.size());
  }
  return rms;
}

// Mean over the four modalities of RMSE / RMS(target): every modality counts the same, whatever its unit.
double NormalizedError(const std::array<double, 4>& rmse, const std::array<double, 4>& rms) {
  double sum = 0;
  for (int i = 0; i < 4; ++i) sum += rmse[i] / rms[i];
  return sum / 4;
}

// RMSE over all outputs by prediction, to check the report's figures (computed without prediction).
double PredictedRmse(const StageRegressor& stage, const SyntheticFernProblem& problem) {
  const Eigen::MatrixXd residual = (problem.targets - stage.PredictAll(problem.pixels)).cast<double>();
  return std::sqrt(residual.squaredNorm() / residual.size());
}

std::vector<uint8_t> Bytes(const StageRegressor& stage) {
  ByteWriter writer;
  stage.Serialize(writer);
  return writer.bytes();
}

StageRegressor FromBytes(const std::vector<uint8_t>& bytes) {
  ByteReader reader(bytes, "test bytes");
  StageRegressor stage = StageRegressor::Deserialize(reader);
  reader.ExpectEnd();
  return stage;
}

TEST(StageRegressor, SelectsThePixelPairTheTargetDependsOn) {
  // Target = step of x7 − x3; with one fern level and a smooth target the first test must read (3, 7).
  SyntheticFernProblem problem = Problem(3000, 5);
  problem.targets.setZero();
  for (int n = 0; n < problem.pixels.num_samples; ++n) {
    const uint8_t* x = problem.pixels.row(n);
    const float d = static_cast<float>(int{x[7]} - int{x[3]});
    for (int p = 0; p < problem.layout.size(); ++p) problem.targets(n, p) = d / 100.f;
  }
  StageOptions options = SmallOptions(RegressorKind::kEsr);
  options.ferns = 4;
  const StageRegressor stage = StageRegressor::Train(problem.pixels, problem.targets, problem.layout, options, 1);
  for (const auto& test : stage.node_tests()) {
    EXPECT_EQ(test.feature_a, 3);
    EXPECT_EQ(test.feature_b, 7);
    EXPECT_LE(std::abs(test.threshold), 51);  // ±0.2 · max|x_a − x_b| ≤ 0.2 · 255
  }
}

TEST(StageRegressor, GlobalStepLowersTheErrorOfTheModularFerns) {
  // Enough samples for the 4·24·16 re-fitted leaves per output not to overfit the smallest modality.
  const SyntheticFernProblem train = Problem(8000, 11);
  const SyntheticFernProblem test = Problem(2000, 12);
  StageOptions options = SmallOptions(RegressorKind::kGombf);
  StageTrainingReport report;
  const StageRegressor refined = StageRegressor::Train(train.pixels, train.targets, train.layout, options, 3, &report);
  options.global_refit = false;
  StageTrainingReport modular_report;
  const StageRegressor modular =
      StageRegressor::Train(train.pixels, train.targets, train.layout, options, 3, &modular_report);

  // The training report: the global step lowers the training error, and the "before" figure is the
  // modular ferns' own error.
  EXPECT_LT(report.training_rmse, 0.8 * report.training_rmse_before_global);
  EXPECT_NEAR(modular_report.training_rmse, report.training_rmse_before_global,
              1e-4 * report.training_rmse_before_global);
  EXPECT_GT(report.seconds_global, 0.0);
  EXPECT_EQ(modular_report.seconds_global, 0.0);
  // The reported errors are what prediction gives on the training samples (float32 leaves).
  EXPECT_NEAR(report.training_rmse, PredictedRmse(refined, train), 1e-4 * report.training_rmse);
  EXPECT_NEAR(modular_report.training_rmse, PredictedRmse(modular, train), 1e-4 * modular_report.training_rmse);
  const auto per_modality = ModalityRmse(refined, train);
  for (int m = 0; m < 4; ++m) EXPECT_NEAR(report.modality_rmse[m], per_modality[m], 1e-4 * per_modality[m]);
  // Same ferns (same node tests), different leaves.
  ASSERT_EQ(refined.node_tests().size(), modular.node_tests().size());
  EXPECT_EQ(std::memcmp(refined.node_tests().data(), modular.node_tests().data(), refined.node_tests().size_bytes()),
            0);

  // And on held-out samples, for every modality.
  const auto rms = ModalityRms(test);
  const auto refined_error = ModalityRmse(refined, test);
  const auto modular_error = ModalityRmse(modular, test);
  for (int m = 0; m < 4; ++m) {
    SCOPED_TRACE(ModalityName(kAllModalities[m]));
    EXPECT_LT(refined_error[m], modular_error[m]);
  }
  EXPECT_LT(NormalizedError(refined_error, rms), 0.85 * NormalizedError(modular_error, rms));
}

TEST(StageRegressor, ChoosesTheRidgeLambdaWithTheLowestValidationError) {
  // Few samples for the 4·24·16 leaves, so λ matters: too small over-fits, too large shrinks to zero.
  const SyntheticFernProblem train = Problem(3000, 51);
  const SyntheticFernProblem validation = Problem(1500, 52);
  const StageValidation held_out{&validation.pixels, &validation.targets};
  StageOptions options = SmallOptions(RegressorKind::kGombf);
  options.ridge_lambda_candidates = {0.001, 0.1, 3.0, 100.0};
  StageTrainingReport report;
  const StageRegressor chosen =
      StageRegressor::Train(train.pixels, train.targets, train.layout, options, 7, &report, &held_out);
  ASSERT_EQ(report.validation_error_per_lambda.size(), 4u);

  // Each candidate's reported validation error is what a stage trained with that λ alone predicts
  // (mean over modalities of RMSE / RMS), and the chosen λ is the one with the smallest.
  const auto rms = ModalityRms(validation);
  size_t best = 0;
  for (size_t i = 0; i < options.ridge_lambda_candidates.size(); ++i) {
    SCOPED_TRACE(options.ridge_lambda_candidates[i]);
    StageOptions single = SmallOptions(RegressorKind::kGombf);
    single.ridge_lambda = options.ridge_lambda_candidates[i];
    StageTrainingReport single_report;
    const StageRegressor stage =
        StageRegressor::Train(train.pixels, train.targets, train.layout, single, 7, &single_report, &held_out);
    const double predicted = NormalizedError(ModalityRmse(stage, validation), rms);
    EXPECT_NEAR(report.validation_error_per_lambda[i], predicted, 1e-4 * predicted);
    EXPECT_DOUBLE_EQ(single_report.validation_error, report.validation_error_per_lambda[i]);
    EXPECT_DOUBLE_EQ(single_report.ridge_lambda, single.ridge_lambda);
    if (report.validation_error_per_lambda[i] < report.validation_error_per_lambda[best]) best = i;
    // The chosen stage is bit for bit the stage trained with the chosen λ alone.
    if (options.ridge_lambda_candidates[i] == report.ridge_lambda) EXPECT_EQ(Bytes(stage), Bytes(chosen));
  }
  EXPECT_DOUBLE_EQ(report.ridge_lambda, options.ridge_lambda_candidates[best]);
  EXPECT_DOUBLE_EQ(report.validation_error, report.validation_error_per_lambda[best]);
  EXPECT_EQ(report.validation_score_per_lambda, report.validation_error_per_lambda);  // no score callback
  // The choice matters here: the extremes are clearly worse than the best.
  EXPECT_GT(report.validation_error_per_lambda.front(), 1.05 * report.validation_error);
  EXPECT_GT(report.validation_error_per_lambda.back(), 1.05 * report.validation_error);
  // The unrefined modular ferns' validation error is reported too.
  StageOptions modular = SmallOptions(RegressorKind::kGombf);
  modular.global_refit = false;
  const StageRegressor unrefined = StageRegressor::Train(train.pixels, train.targets, train.layout, modular, 7);
  const double unrefined_error = NormalizedError(ModalityRmse(unrefined, validation), rms);
  EXPECT_NEAR(report.validation_error_before_global, unrefined_error, 1e-4 * unrefined_error);
}

TEST(StageRegressor, AScoreCallbackJudgesTheCandidatesAsTheyWouldBeStored) {
  const SyntheticFernProblem train = Problem(3000, 61);
  const SyntheticFernProblem validation = Problem(1000, 62);
  StageOptions options = SmallOptions(RegressorKind::kGombf);
  options.leaf_precision = LeafPrecision::kInt16;
  options.ridge_lambda_candidates = {0.003, 0.3, 30.0};
  // Judge by the rotation error alone, and keep what the callback was shown.
  std::vector<std::vector<uint8_t>> shown;
  StageValidation held_out{&validation.pixels, &validation.targets, [&](const StageRegressor& candidate) {
                             shown.push_back(Bytes(candidate));
                             return ModalityRmse(candidate, validation)[static_cast<int>(Modality::kRotation)];
                           }};
  StageTrainingReport report;
  const StageRegressor chosen =
      StageRegressor::Train(train.pixels, train.targets, train.layout, options, 9, &report, &held_out);
  ASSERT_EQ(shown.size(), 3u);
  ASSERT_EQ(report.validation_score_per_lambda.size(), 3u);
  const size_t best =
      std::min_element(report.validation_score_per_lambda.begin(), report.validation_score_per_lambda.end()) -
      report.validation_score_per_lambda.begin();
  EXPECT_EQ(report.ridge_lambda, options.ridge_lambda_candidates[best]);
  EXPECT_EQ(Bytes(chosen), shown[best]);
  for (size_t i = 0; i < 3; ++i) {
    // Each candidate shown is the stage (int16 leaves included) that λ alone trains.
    StageOptions single = options;
    single.ridge_lambda_candidates.clear();
    single.ridge_lambda = options.ridge_lambda_candidates[i];
    EXPECT_EQ(Bytes(StageRegressor::Train(train.pixels, train.targets, train.layout, single, 9)), shown[i]) << i;
  }
}

TEST(StageRegressor, LambdaCandidatesNeedValidationAndTheGlobalStep) {
  const SyntheticFernProblem train = Problem(500, 55);
  StageOptions options = SmallOptions(RegressorKind::kGombf);
  options.ridge_lambda_candidates = {0.1, 1.0};
  EXPECT_NE(testing::ErrorMessageOf([&] {
              StageRegressor::Train(train.pixels, train.targets, train.layout, options, 1);
            }).find("needs validation samples"),
            std::string::npos);
  const SyntheticFernProblem validation = Problem(200, 56);
  const StageValidation broken{&validation.pixels, &validation.targets,
                               [](const StageRegressor&) { return std::nan(""); }};
  EXPECT_NE(testing::ErrorMessageOf([&] {
              StageRegressor::Train(train.pixels, train.targets, train.layout, options, 1, nullptr, &broken);
            }).find("validation score of ridge λ = 0.1 is nan (not finite)"),
            std::string::npos);
  options.kind = RegressorKind::kEsr;
  EXPECT_NE(testing::ErrorMessageOf([&] { options.Validate(); }).find("not to ESR"), std::string::npos);
  options.kind = RegressorKind::kGombf;
  options.ridge_lambda_candidates = {0.1, -2.0};
  EXPECT_NE(testing::ErrorMessageOf([&] { options.Validate(); }).find("candidate -2"), std::string::npos);
}

TEST(StageRegressor, DisplacementsTakeTheirOwnRidgeLambdaAndTheOtherOutputsKeepTheirs) {
  const SyntheticFernProblem train = Problem(3000, 57);
  StageOptions options = SmallOptions(RegressorKind::kGombf);
  options.leaf_precision = LeafPrecision::kFloat32;  // the leaves as solved
  options.ridge_lambda = 0.5;
  const StageRegressor plain = StageRegressor::Train(train.pixels, train.targets, train.layout, options, 9);
  StageOptions strong = options;
  strong.ridge_lambda = 5;
  const StageRegressor all_strong = StageRegressor::Train(train.pixels, train.targets, train.layout, strong, 9);
  StageOptions split = options;
  split.displacement_ridge_lambda = 5;
  StageTrainingReport report;
  const StageRegressor d_strong = StageRegressor::Train(train.pixels, train.targets, train.layout, split, 9, &report);
  // D's columns are the λ = 5 solution's, every other column the λ = 0.5 solution's, exactly.
  const int d_first = train.layout.offset(Modality::kDisplacement);
  ASSERT_GT(train.layout.length(Modality::kDisplacement), 0);
  int differs_from_plain = 0;
  for (int k = 0; k < plain.num_ferns(); ++k)
    for (int l = 0; l < (1 << plain.depth()); ++l)
      for (int p = 0; p < train.layout.size(); ++p) {
        const StageRegressor& expected = p >= d_first ? all_strong : plain;
        ASSERT_EQ(d_strong.LeafValue(k, l, p), expected.LeafValue(k, l, p)) << k << " " << l << " " << p;
        differs_from_plain += p >= d_first && d_strong.LeafValue(k, l, p) != plain.LeafValue(k, l, p);
      }
  EXPECT_GT(differs_from_plain, 0);
  EXPECT_EQ(report.ridge_lambda, 0.5);
  // The reported training RMSE is still what prediction gives.
  EXPECT_NEAR(report.training_rmse, PredictedRmse(d_strong, train), 1e-4 * report.training_rmse);
  // λ_D equal to λ is the plain stage, byte for byte.
  split.displacement_ridge_lambda = options.ridge_lambda;
  EXPECT_EQ(Bytes(StageRegressor::Train(train.pixels, train.targets, train.layout, split, 9)), Bytes(plain));
  // Refused: for ESR, with λ candidates, negative.
  split.displacement_ridge_lambda = 5;
  split.kind = RegressorKind::kEsr;
  EXPECT_NE(testing::ErrorMessageOf([&] { split.Validate(); }).find("its own for D applies to GoMBF"),
            std::string::npos);
  split.kind = RegressorKind::kGombf;
  split.ridge_lambda_candidates = {1, 3};
  EXPECT_NE(testing::ErrorMessageOf([&] { split.Validate(); }).find("needs one ridge λ, not 2 candidates"),
            std::string::npos);
  split.ridge_lambda_candidates.clear();
  split.displacement_ridge_lambda = -1;
  EXPECT_NE(testing::ErrorMessageOf([&] { split.Validate(); }).find("displacement ridge lambda = -1"),
            std::string::npos);
}

TEST(StageRegressor, GombfFitsBetterThanEsrAtEqualFernBudget) {
  const SyntheticFernProblem train = Problem(4000, 21);
  const SyntheticFernProblem test = Problem(2000, 22);
  const StageOptions gombf_options = SmallOptions(RegressorKind::kGombf);  // 4 × 24 ferns
  const StageOptions esr_options = SmallOptions(RegressorKind::kEsr);      // 96 ferns
  ASSERT_EQ(gombf_options.total_ferns(), esr_options.total_ferns());
  const StageRegressor gombf = StageRegressor::Train(train.pixels, train.targets, train.layout, gombf_options, 4);
  StageTrainingReport esr_report;
  const StageRegressor esr =
      StageRegressor::Train(train.pixels, train.targets, train.layout, esr_options, 4, &esr_report);
  EXPECT_NEAR(esr_report.training_rmse, PredictedRmse(esr, train), 1e-4 * esr_report.training_rmse);
  EXPECT_EQ(esr_report.training_rmse, esr_report.training_rmse_before_global);
  const auto rms = ModalityRms(test);
  const auto gombf_error = ModalityRmse(gombf, test);
  const auto esr_error = ModalityRmse(esr, test);
  const double gombf_normalized = NormalizedError(gombf_error, rms);
  const double esr_normalized = NormalizedError(esr_error, rms);
  RecordProperty("gombf_normalized_error", std::to_string(gombf_normalized));
  RecordProperty("esr_normalized_error", std::to_string(esr_normalized));
  EXPECT_LT(gombf_normalized, 0.85 * esr_normalized);
  // ESR's random projections are dominated by D (136 values in pixels): the rotation, three values in
  // radians, is where the modular ferns help most.
  const int rotation = static_cast<int>(Modality::kRotation);
  EXPECT_LT(gombf_error[rotation], 0.8 * esr_error[rotation]);
}

TEST(StageRegressor, SerializationRoundTripIsExactForEveryPrecision) {
  const SyntheticFernProblem train = Problem(1500, 31);
  const SyntheticFernProblem test = Problem(200, 32);
  for (LeafPrecision precision : {LeafPrecision::kFloat32, LeafPrecision::kInt16, LeafPrecision::kInt8}) {
    SCOPED_TRACE(LeafPrecisionName(precision));
    StageOptions options = SmallOptions(RegressorKind::kGombf);
    options.ferns_per_modality = 6;
    options.leaf_precision = precision;
    const StageRegressor stage = StageRegressor::Train(train.pixels, train.targets, train.layout, options, 5);
    const std::vector<uint8_t> bytes = Bytes(stage);
    const StageRegressor loaded = FromBytes(bytes);
    EXPECT_EQ(Bytes(loaded), bytes);
    EXPECT_EQ(loaded.output_size(), train.layout.size());
    EXPECT_EQ(loaded.num_features(), train.pixels.num_features);
    EXPECT_EQ(loaded.num_ferns(), 24);
    EXPECT_EQ(loaded.leaf_precision(), precision);
    for (int n = 0; n < test.pixels.num_samples; ++n) {
      const Eigen::VectorXf a = stage.Predict(test.pixels.row(n));
      const Eigen::VectorXf b = loaded.Predict(test.pixels.row(n));
      ASSERT_EQ(std::memcmp(a.data(), b.data(), sizeof(float) * a.size()), 0) << "sample " << n;
    }
  }
}

TEST(StageRegressor, SameSeedGivesIdenticalBytesWithOneOrTwoThreads) {
  const SyntheticFernProblem train = Problem(9000, 41);  // > 2 sample chunks, so the partition matters
  const int saved = omp_get_max_threads();
  for (RegressorKind kind : {RegressorKind::kGombf, RegressorKind::kEsr}) {
    SCOPED_TRACE(RegressorKindName(kind));
    StageOptions options = SmallOptions(kind);
    options.ferns_per_modality = 8;
    options.ferns = 16;
    options.depth = 5;
    options.leaf_precision = LeafPrecision::kFloat32;
    omp_set_num_threads(1);
    const auto one = Bytes(StageRegressor::Train(train.pixels, train.targets, train.layout, options, 6));
    omp_set_num_threads(2);
    const auto two = Bytes(StageRegressor::Train(train.pixels, train.targets, train.layout, options, 6));
    options.threads = 2;
    omp_set_num_threads(1);
    const auto explicit_two = Bytes(StageRegressor::Train(train.pixels, train.targets, train.layout, options, 6));
    EXPECT_EQ(one, two);
    EXPECT_EQ(one, explicit_two);
    const auto other_seed = Bytes(StageRegressor::Train(train.pixels, train.targets, train.layout, options, 7));
    EXPECT_NE(one, other_seed);
  }
  omp_set_num_threads(saved);
}

// The quantisation tests' problem: 3,000 training and 500 test samples, a GoMBF stage per precision.
struct QuantisationProblem {
  SyntheticFernProblem train = Problem(3000, 51);
  SyntheticFernProblem test = Problem(500, 52);
  StageRegressor TrainAt(LeafPrecision precision) const {
    StageOptions options = SmallOptions(RegressorKind::kGombf);
    options.leaf_precision = precision;
    return StageRegressor::Train(train.pixels, train.targets, train.layout, options, 8);
  }
  // RMS difference of `stage`'s test predictions from `reference` in modality m, over that modality's RMS.
  double Deviation(const StageRegressor& stage, const Eigen::MatrixXf& reference, Modality m) const {
    const Eigen::MatrixXf diff =
        (stage.PredictAll(test.pixels) - reference).middleCols(test.layout.offset(m), test.layout.length(m));
    return std::sqrt(diff.cast<double>().squaredNorm() / diff.size()) / ModalityRms(test)[static_cast<int>(m)];
  }
};

// The largest |leaf| of output p over every fern and leaf: the quantisation step's scale.
float LargestLeaf(const StageRegressor& stage, int p) {
  float largest = 0;
  for (int k = 0; k < stage.num_ferns(); ++k)
    for (int l = 0; l < (1 << stage.depth()); ++l) largest = std::max(largest, std::abs(stage.LeafValue(k, l, p)));
  return largest;
}

TEST(StageRegressor, QuantisedLeavesStayCloseToFloat) {
  const QuantisationProblem problem;
  const StageRegressor f32 = problem.TrainAt(LeafPrecision::kFloat32);
  const StageRegressor i16 = problem.TrainAt(LeafPrecision::kInt16);
  const StageRegressor i8 = problem.TrainAt(LeafPrecision::kInt8);
  const Eigen::MatrixXf reference = f32.PredictAll(problem.test.pixels);
  for (Modality m : kAllModalities) {
    SCOPED_TRACE(ModalityName(m));
    EXPECT_LT(problem.Deviation(i16, reference, m), 1e-3);
    EXPECT_LT(problem.Deviation(i8, reference, m), 0.1);
  }
  // Every quantised leaf is within half a step of the float leaf.
  for (int p = 0; p < problem.train.layout.size(); p += 17) {
    const float step = std::abs(i16.LeafValue(0, 0, p) - f32.LeafValue(0, 0, p));
    EXPECT_LE(step, 0.5f * LargestLeaf(f32, p) / 32767 * 1.001f);
  }
}

TEST(StageRegressor, Int16LeavesRequantiseToInt8AndNeverToAFinerPrecision) {
  const QuantisationProblem problem;
  const StageRegressor i16 = problem.TrainAt(LeafPrecision::kInt16);
  const StageRegressor i8 = i16.WithLeafPrecision(LeafPrecision::kInt8);
  EXPECT_EQ(i8.leaf_precision(), LeafPrecision::kInt8);
  // Each int8 leaf is the int16 leaf's value rounded to its output's int8 step (max |leaf| / 127).
  for (int p = 0; p < problem.train.layout.size(); ++p) {
    const float half_step = 0.5f * LargestLeaf(i16, p) / 127 * 1.001f;
    for (int k = 0; k < i16.num_ferns(); k += 5)
      for (int l = 0; l < (1 << i16.depth()); ++l)
        EXPECT_LE(std::abs(i8.LeafValue(k, l, p) - i16.LeafValue(k, l, p)), half_step)
            << "output " << p << ", fern " << k << ", leaf " << l;
  }
  // Predicting as close to the int16 stage as int8 training is to float32 (the test above).
  const Eigen::MatrixXf reference = i16.PredictAll(problem.test.pixels);
  for (Modality m : kAllModalities) EXPECT_LT(problem.Deviation(i8, reference, m), 0.1) << ModalityName(m);
  // The same precision is a copy; a finer one is refused, naming both.
  EXPECT_EQ(i16.WithLeafPrecision(LeafPrecision::kInt16).PredictAll(problem.test.pixels), reference);
  for (const StageRegressor* stage : {&i16, &i8}) {
    try {
      (void)stage->WithLeafPrecision(LeafPrecision::kFloat32);
      ADD_FAILURE() << "re-quantising to a finer precision was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("cannot be stored as float32"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW((void)i8.WithLeafPrecision(LeafPrecision::kInt16), Error);
}

TEST(StageRegressor, PredictAllMatchesPredictAndPredictAddAdds) {
  const SyntheticFernProblem train = Problem(1500, 61);
  StageOptions options = SmallOptions(RegressorKind::kEsr);
  options.ferns = 12;
  options.leaf_precision = LeafPrecision::kInt16;
  const StageRegressor stage = StageRegressor::Train(train.pixels, train.targets, train.layout, options, 9);
  const Eigen::MatrixXf all = stage.PredictAll(train.pixels, 2);
  for (int n = 0; n < 50; ++n) {
    const Eigen::VectorXf one = stage.Predict(train.pixels.row(n));
    EXPECT_EQ(Eigen::VectorXf(all.row(n).transpose()), one);
    Eigen::VectorXf delta = Eigen::VectorXf::Constant(stage.output_size(), 1.0f);
    stage.PredictAdd(train.pixels.row(n), delta.data());
    EXPECT_TRUE(delta.isApprox(one + Eigen::VectorXf::Ones(stage.output_size()), 1e-6f));
  }
}

TEST(StageRegressor, PredictAddBatchEqualsPredictAddBitForBit) {
  const SyntheticFernProblem train = Problem(1500, 62);
  StageOptions options = SmallOptions(RegressorKind::kGombf);
  const StageRegressor exact = StageRegressor::Train(train.pixels, train.targets, train.layout, options, 10);
  const int M = train.pixels.num_features, P = exact.output_size();
  for (LeafPrecision precision : {LeafPrecision::kFloat32, LeafPrecision::kInt16, LeafPrecision::kInt8}) {
    const StageRegressor stage = precision == LeafPrecision::kFloat32 ? exact : exact.WithLeafPrecision(precision);
    StageRegressor::PredictionScratch scratch;
    // 300: more samples than the byte-lane leaf counts take (MostFrequentLeaf's histogram path).
    for (int count : {1, 3, 4, 17, 40, 300}) {
      // Rows repeat (as the tracker's starts reach the same leaves): every third is row 0.
      std::vector<uint8_t> pixels(static_cast<size_t>(count) * M);
      for (int n = 0; n < count; ++n)
        std::copy_n(train.pixels.row(n % 3 == 0 ? 0 : n), M, pixels.begin() + static_cast<size_t>(n) * M);
      std::vector<float> batch(static_cast<size_t>(count) * P, 0.5f);
      stage.PredictAddBatch(pixels.data(), count, batch.data(), scratch);
      // The same pixels feature-major, with a stride above the least one.
      const int stride = StageRegressor::FeatureMajorStride(count) + 16;
      std::vector<uint8_t> feature_major(static_cast<size_t>(M) * stride, 0);
      for (int n = 0; n < count; ++n)
        for (int m = 0; m < M; ++m) feature_major[static_cast<size_t>(m) * stride + n] = pixels[n * M + m];
      std::vector<float> from_columns(static_cast<size_t>(count) * P, 0.5f);
      stage.PredictAddFeatureMajor(feature_major.data(), stride, count, from_columns.data(), scratch);
      EXPECT_EQ(from_columns, batch) << LeafPrecisionName(precision) << ", " << count << " samples";
      for (int n = 0; n < count; ++n) {
        std::vector<float> one(P, 0.5f);
        stage.PredictAdd(pixels.data() + static_cast<size_t>(n) * M, one.data());
        EXPECT_TRUE(std::equal(one.begin(), one.end(), batch.begin() + static_cast<size_t>(n) * P))
            << LeafPrecisionName(precision) << ", sample " << n << " of " << count;
      }
    }
    std::vector<uint8_t> columns(static_cast<size_t>(M) * 16);
    std::vector<float> delta(static_cast<size_t>(17) * P);
    EXPECT_THROW(stage.PredictAddFeatureMajor(columns.data(), 16, 17, delta.data(), scratch), Error);
  }
}

TEST(StageRegressor, BadOptionsAreRejectedNamingTheOption) {
  auto message = [](auto change) {
    StageOptions options;
    change(options);
    return ErrorMessageOf([&] { options.Validate(); });
  };
  EXPECT_EQ(message([](StageOptions&) {}), "(no error)");
  EXPECT_EQ(message([](StageOptions& o) { o.depth = 0; }), "stage options: fern depth = 0 (expected 1..8)");
  EXPECT_EQ(message([](StageOptions& o) { o.depth = 9; }), "stage options: fern depth = 9 (expected 1..8)");
  EXPECT_EQ(message([](StageOptions& o) { o.ferns = 0; }), "stage options: ferns = 0 (expected 1..16384)");
  EXPECT_EQ(message([](StageOptions& o) { o.ferns_per_modality = -3; }),
            "stage options: ferns per modality = -3 (expected 1..4096)");
  EXPECT_EQ(message([](StageOptions& o) { o.shrinkage = -1; }),
            "stage options: shrinkage = -1 (expected a finite value >= 0)");
  EXPECT_EQ(message([](StageOptions& o) { o.ridge_lambda = 0; }),
            "stage options: ridge lambda = 0 (expected a finite value > 0)");
  EXPECT_EQ(message([](StageOptions& o) { o.ridge_lambda = std::nan(""); }),
            "stage options: ridge lambda = nan (expected a finite value > 0)");
  EXPECT_EQ(message([](StageOptions& o) { o.threads = -1; }), "stage options: threads = -1 (0 means all cores)");
  EXPECT_EQ(message([](StageOptions& o) {
              o.ferns_per_modality = 200;
              o.depth = 6;
            }),
            "stage options: GoMBF's global optimisation would solve for 51200 leaves (4 × 200 ferns × 2^6), at most "
            "20480 fit a dense ridge system");
  // ESR has no global step, so the same fern count is fine there.
  EXPECT_EQ(message([](StageOptions& o) {
              o.kind = RegressorKind::kEsr;
              o.ferns_per_modality = 200;
              o.depth = 6;
            }),
            "(no error)");
  EXPECT_EQ(ErrorMessageOf([] { ParseRegressorKind("ferns"); }),
            "unknown regressor kind 'ferns' (expected gombf or esr)");
  EXPECT_EQ(ErrorMessageOf([] { ParseLeafPrecision("fp16"); }),
            "unknown leaf precision 'fp16' (expected float32, int16 or int8)");
  EXPECT_EQ(ParseLeafPrecision(LeafPrecisionName(LeafPrecision::kInt8)), LeafPrecision::kInt8);
  EXPECT_EQ(ParseRegressorKind(RegressorKindName(RegressorKind::kEsr)), RegressorKind::kEsr);
}

TEST(StageRegressor, BadTrainingInputsAreRejected) {
  SyntheticFernProblem problem = Problem(100, 71);
  const StageOptions options = SmallOptions(RegressorKind::kEsr);
  const Eigen::MatrixXf short_targets = problem.targets.topRows(99);
  EXPECT_EQ(ErrorMessageOf([&] { StageRegressor::Train(problem.pixels, short_targets, problem.layout, options, 1); }),
            "stage training: targets are 99×148, expected 100×148 (N × P)");
  EXPECT_EQ(
      ErrorMessageOf([&] { StageRegressor::Train(problem.pixels, problem.targets, MotionLayout{5}, options, 1); }),
      "stage training: targets are 100×148, expected 100×147 (N × P)");
  problem.targets(3, 4) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(ErrorMessageOf([&] { StageRegressor::Train(problem.pixels, problem.targets, problem.layout, options, 1); }),
            "stage training: the targets contain NaN or infinite values");
}

TEST(StageRegressor, CorruptedBytesAreRejected) {
  const SyntheticFernProblem train = Problem(800, 81);
  StageOptions options = SmallOptions(RegressorKind::kEsr);
  options.ferns = 4;
  const std::vector<uint8_t> bytes =
      Bytes(StageRegressor::Train(train.pixels, train.targets, train.layout, options, 2));
  // Every single flipped byte is caught: in the size prefix as an overrun or mismatch, elsewhere by the CRC.
  for (size_t i = 0; i < bytes.size(); i += 97) {
    std::vector<uint8_t> corrupted = bytes;
    corrupted[i] ^= 0x20;
    EXPECT_NE(ErrorMessageOf([&] { FromBytes(corrupted); }), "(no error)") << "byte " << i;
  }
  std::vector<uint8_t> flipped = bytes;
  flipped[40] ^= 1;
  EXPECT_EQ(
      ErrorMessageOf([&] { FromBytes(flipped); }),
      fmt::format("test bytes: stage regressor: checksum mismatch ({} bytes; corrupted data)", bytes.size() - 12));
  const std::vector<uint8_t> truncated(bytes.begin(), bytes.end() - 3);
  EXPECT_EQ(ErrorMessageOf([&] { FromBytes(truncated); }).substr(0, 11), "test bytes:");
  // A payload with a valid checksum but inconsistent content is still rejected by the field checks.
  ByteWriter payload;
  payload.Put<uint32_t>(0x47545347);
  payload.Put<uint32_t>(1);
  payload.Put<uint8_t>(1);
  payload.Put<uint8_t>(0);
  for (int32_t v : {148, 48, 9, 4}) payload.Put<int32_t>(v);
  ByteWriter outer;
  outer.PutVector(payload.bytes());
  outer.Put<uint32_t>(Crc32(payload.bytes()));
  EXPECT_EQ(ErrorMessageOf([&] { FromBytes(outer.bytes()); }),
            "test bytes: stage regressor: fern depth 9 (expected 1..8)");
}

}  // namespace
}  // namespace gombf
