// `gombf train` end to end on a tiny procedural set: tracker, CSV log, plot, --resume, bad inputs; and
// `gombf bench predict` on the tracker it trains.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "gombf/model/model_file.h"
#include "testing/procedural_faces.h"
#include "gombf/regression/tracker_file.h"
#include "cli_run.h"
#include "test_support.h"

namespace gombf {
namespace {

namespace fs = std::filesystem;
using CliRun = testing::CliResult;
CliRun RunCli(const std::string& arguments, const std::string& environment = "") {
  return testing::RunGombf(arguments, environment);
}

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// A procedural face model, a 24-image training set and an 8-image validation set written under `dir`.
struct TrainingFiles {
  std::filesystem::path dir, model, train_gds, validation_gds;
};
TrainingFiles WriteTrainingFiles(const std::string& name, uint64_t seed) {
  TrainingFiles files;
  files.dir = testing::ScratchDir(name);
  const FaceModel model = testing::ProceduralFaceModel();
  files.model = files.dir / "face.gfm";
  WriteFaceModel(files.model, model);
  testing::ProceduralSet train = testing::MakeProceduralSet(model, 24, seed, 112, 112, "train");
  testing::ProceduralSet validation = testing::MakeProceduralSet(model, 8, seed + 1, 112, 112, "validation");
  files.train_gds = testing::WriteProceduralSet(train, files.dir / "train", "train");
  files.validation_gds = testing::WriteProceduralSet(validation, files.dir / "validation", "validation");
  return files;
}

// A small, quick training run's options (2 stages, 4 × 8 ferns of depth 3, 120 features).
constexpr char kSmallTraining[] = "--stages 2 --ferns 8 --depth 3 --features 120 --starts 6,3,3 --threads 2";

TEST(TrainCommand, TrainsLogsPlotsAndRefusesAnotherModel) {
  const TrainingFiles files = WriteTrainingFiles("cli_train", 1);
  const auto& dir = files.dir;
  const FaceModel model = ReadFaceModel(files.model);
  const auto& train_gds = files.train_gds;
  const auto& validation_gds = files.validation_gds;
  const std::string rest = fmt::format(" --data {} --validation {} {} --out {}", train_gds.string(),
                                       validation_gds.string(), kSmallTraining, (dir / "t.gmbf").string());
  const std::string common = "train --model " + (dir / "face.gfm").string() + rest;
  const CliRun run = RunCli(
      common + fmt::format(" --log {} --plot {}", (dir / "stages.csv").string(), (dir / "convergence.png").string()));
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("stage  2: train error"), std::string::npos) << run.output;
  const TrainedTracker tracker = ReadTrackerFile(dir / "t.gmbf", model);
  EXPECT_TRUE(tracker.complete());
  EXPECT_EQ(tracker.cascade.num_stages(), 2);
  EXPECT_EQ(tracker.training.data_files, std::vector<std::string>{train_gds.string()});
  const std::string csv = ReadText(dir / "stages.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4) << csv;  // header + stages 0, 1, 2
  EXPECT_EQ(csv.rfind("stage,train_error_mean,", 0), 0u) << csv;
  EXPECT_GT(std::filesystem::file_size(dir / "convergence.png"), 1000u);

  const CliRun plot = RunCli(fmt::format("train-plot --log {0} --log {0} --label a --label b --out {1}",
                                         (dir / "stages.csv").string(), (dir / "both.png").string()));
  EXPECT_EQ(plot.status, 0) << plot.output;
  EXPECT_GT(std::filesystem::file_size(dir / "both.png"), 1000u);
  const CliRun bad_plot =
      RunCli(fmt::format("train-plot --log {} --out {}", (dir / "face.gfm").string(), (dir / "bad.png").string()));
  EXPECT_EQ(bad_plot.status, 1) << bad_plot.output;
  EXPECT_NE(bad_plot.output.find("not a `gombf train --log` CSV"), std::string::npos) << bad_plot.output;

  // bench predict on the trained tracker: timing per thread count, and the batched frame equals the
  // starts run one at a time.
  const CliRun bench = RunCli(fmt::format(
      "bench predict --model {} --tracker {} --data {} --starts 5 --threads 1,2 --rounds 2 --json {}",
      (dir / "face.gfm").string(), (dir / "t.gmbf").string(), validation_gds.string(), (dir / "bench.json").string()));
  ASSERT_EQ(bench.status, 0) << bench.output;
  const nlohmann::json figures = nlohmann::json::parse(ReadText(dir / "bench.json"));
  EXPECT_EQ(figures["images"], 8);
  EXPECT_EQ(figures["starts"], 5);
  ASSERT_EQ(figures["timing"].size(), 2u);
  EXPECT_GT(figures["timing"][0]["wall_ms_median"].get<double>(), 0.0);
  EXPECT_EQ(figures["one_start_at_a_time"]["max_difference"].get<double>(), 0.0);
  EXPECT_GT(figures["error"]["mean"].get<double>(), 0.0);
  EXPECT_LT(figures["error"]["mean"].get<double>(), figures["error"]["start_mean"].get<double>());
  const CliRun bad_threads =
      RunCli(fmt::format("bench predict --model {} --tracker {} --data {} --threads 1,x", (dir / "face.gfm").string(),
                         (dir / "t.gmbf").string(), validation_gds.string()));
  EXPECT_EQ(bad_threads.status, 105) << bad_threads.output;  // refused while parsing (cli/option_ranges.h)
  EXPECT_NE(bad_threads.output.find("--threads: in '1,x': 'x' is not an integer"), std::string::npos)
      << bad_threads.output;

  const CliRun again = RunCli(common + " --resume");
  EXPECT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("nothing to resume"), std::string::npos) << again.output;

  FaceModel other = model;
  other.neutral_vertices(0, 3) += 0.25f;
  WriteFaceModel(dir / "other.gfm", other);
  const CliRun mismatch = RunCli("train --model " + (dir / "other.gfm").string() + rest + " --resume");
  EXPECT_EQ(mismatch.status, 1) << mismatch.output;
  EXPECT_NE(mismatch.output.find(fmt::format("{:016x}", other.Fingerprint())), std::string::npos) << mismatch.output;
}

TEST(TrainCommand, Int8LeavesFromTrainingOrFromTrackerConvert) {
  const TrainingFiles files = WriteTrainingFiles("cli_train_int8", 3);
  const auto& dir = files.dir;
  const FaceModel model = ReadFaceModel(files.model);
  const std::string train =
      fmt::format("train --model {} --data {} {} ", files.model.string(), files.train_gds.string(), kSmallTraining);
  const fs::path int16_path = dir / "int16.gmbf", int8_path = dir / "int8.gmbf", converted = dir / "converted.gmbf";
  ASSERT_EQ(RunCli(train + "--out " + int16_path.string()).status, 0);
  const CliRun trained_int8 = RunCli(train + "--leaf-precision int8 --out " + int8_path.string());
  ASSERT_EQ(trained_int8.status, 0) << trained_int8.output;
  const TrainedTracker int8_tracker = ReadTrackerFile(int8_path, model);
  EXPECT_EQ(int8_tracker.cascade.options().stage.leaf_precision, LeafPrecision::kInt8);
  for (const auto& stage : int8_tracker.cascade.stages())
    EXPECT_EQ(stage.regressor.leaf_precision(), LeafPrecision::kInt8);

  const CliRun convert =
      RunCli(fmt::format("tracker-convert {} --leaf-precision int8 -o {}", int16_path.string(), converted.string()));
  ASSERT_EQ(convert.status, 0) << convert.output;
  EXPECT_NE(convert.output.find("int16 → int8 leaves"), std::string::npos) << convert.output;
  const TrainedTracker original = ReadTrackerFile(int16_path, model), smaller = ReadTrackerFile(converted, model);
  EXPECT_EQ(smaller.cascade.options().stage.leaf_precision, LeafPrecision::kInt8);
  ASSERT_EQ(smaller.cascade.num_stages(), original.cascade.num_stages());
  EXPECT_LT(fs::file_size(converted), fs::file_size(int16_path));
  // The same ferns, leaves within one int8 step (max |leaf| / 127) of the int16 tracker's.
  for (int s = 0; s < original.cascade.num_stages(); ++s) {
    const StageRegressor& a = original.cascade.stages()[s].regressor;
    const StageRegressor& b = smaller.cascade.stages()[s].regressor;
    ASSERT_EQ(a.num_ferns(), b.num_ferns());
    for (int p = 0; p < a.output_size(); p += 7) {
      float max_leaf = 0;
      for (int k = 0; k < a.num_ferns(); ++k)
        for (int l = 0; l < (1 << a.depth()); ++l) max_leaf = std::max(max_leaf, std::abs(a.LeafValue(k, l, p)));
      for (int k = 0; k < a.num_ferns(); ++k)
        EXPECT_LE(std::abs(a.LeafValue(k, 3, p) - b.LeafValue(k, 3, p)), 0.5f * max_leaf / 127 * 1.001f);
    }
  }
  // The converted tracker still aligns the validation faces.
  const CliRun bench = RunCli(fmt::format(
      "bench predict --model {} --tracker {} --data {} --threads 1 --rounds 1 "
      "--no-dlib --json {}",
      files.model.string(), converted.string(), files.validation_gds.string(), (dir / "bench.json").string()));
  ASSERT_EQ(bench.status, 0) << bench.output;
  const nlohmann::json figures = nlohmann::json::parse(ReadText(dir / "bench.json"));
  EXPECT_EQ(figures["leaf_precision"], "int8");
  EXPECT_LT(figures["error"]["mean"].get<double>(), figures["error"]["start_mean"].get<double>());

  // Refused: a finer precision than the file's, a missing file, the input as the output.
  const CliRun finer =
      RunCli(fmt::format("tracker-convert {} --leaf-precision int16 -o {}", converted.string(), (dir / "x").string()));
  EXPECT_EQ(finer.status, 1) << finer.output;
  EXPECT_NE(finer.output.find("has int8 leaves; int16 is finer"), std::string::npos) << finer.output;
  EXPECT_FALSE(fs::exists(dir / "x"));
  const CliRun missing = RunCli(fmt::format("tracker-convert {} --leaf-precision int8 -o {}",
                                            (dir / "none.gmbf").string(), (dir / "y.gmbf").string()));
  EXPECT_EQ(missing.status, 1) << missing.output;
  EXPECT_NE(missing.output.find("none.gmbf"), std::string::npos) << missing.output;
  const auto size_before = fs::file_size(int16_path);
  const CliRun onto_itself =
      RunCli(fmt::format("tracker-convert {0} --leaf-precision int8 -o {0}", int16_path.string()));
  EXPECT_EQ(onto_itself.status, 1) << onto_itself.output;
  EXPECT_NE(onto_itself.output.find("is the same file as the input"), std::string::npos) << onto_itself.output;
  EXPECT_EQ(fs::file_size(int16_path), size_before);
}

TEST(TrainCommand, TrackerConvertKeepsTheFirstStages) {
  const TrainingFiles files = WriteTrainingFiles("cli_convert_stages", 5);
  const auto& dir = files.dir;
  const FaceModel model = ReadFaceModel(files.model);
  const fs::path full_path = dir / "full.gmbf", first_path = dir / "first.gmbf", small_path = dir / "small.gmbf";
  ASSERT_EQ(RunCli(fmt::format("train --model {} --data {} {} --out {}", files.model.string(), files.train_gds.string(),
                               kSmallTraining, full_path.string()))
                .status,
            0);
  const TrainedTracker full = ReadTrackerFile(full_path, model);
  ASSERT_GE(full.cascade.num_stages(), 2);
  const CliRun first =
      RunCli(fmt::format("tracker-convert {} --stages 1 -o {}", full_path.string(), first_path.string()));
  ASSERT_EQ(first.status, 0) << first.output;
  EXPECT_NE(first.output.find(fmt::format("{} → 1 stages", full.cascade.num_stages())), std::string::npos)
      << first.output;
  const TrainedTracker kept = ReadTrackerFile(first_path, model);
  EXPECT_EQ(kept.cascade.num_stages(), 1);
  EXPECT_TRUE(kept.complete());
  EXPECT_EQ(kept.cascade.options().stage.leaf_precision, full.cascade.options().stage.leaf_precision);
  // The stage kept is the first one, unchanged: the same features and leaves.
  const auto& a = full.cascade.stages()[0];
  const auto& b = kept.cascade.stages()[0];
  ASSERT_EQ(a.regressor.num_ferns(), b.regressor.num_ferns());
  for (int k = 0; k < a.regressor.num_ferns(); k += 3)
    for (int p = 0; p < a.regressor.output_size(); p += 11)
      EXPECT_EQ(a.regressor.LeafValue(k, 1, p), b.regressor.LeafValue(k, 1, p));
  // With a coarser precision at once; tracker-info reports the stages.
  ASSERT_EQ(RunCli(fmt::format("tracker-convert {} --stages 1 --leaf-precision int8 -o {}", full_path.string(),
                               small_path.string()))
                .status,
            0);
  EXPECT_LT(fs::file_size(small_path), fs::file_size(first_path));
  const CliRun info = RunCli("tracker-info " + small_path.string());
  EXPECT_NE(info.output.find("1 of 1 planned"), std::string::npos) << info.output;
  // Refused: more stages than the tracker has, nothing to convert; no output left behind.
  const CliRun too_many = RunCli(fmt::format("tracker-convert {} --stages {} -o {}", full_path.string(),
                                             full.cascade.num_stages() + 1, (dir / "x.gmbf").string()));
  EXPECT_EQ(too_many.status, 1) << too_many.output;
  EXPECT_NE(too_many.output.find(fmt::format("has {} stages", full.cascade.num_stages())), std::string::npos)
      << too_many.output;
  const CliRun nothing = RunCli(fmt::format("tracker-convert {} -o {}", full_path.string(), (dir / "y.gmbf").string()));
  EXPECT_EQ(nothing.status, 1) << nothing.output;
  EXPECT_NE(nothing.output.find("nothing to convert"), std::string::npos) << nothing.output;
  EXPECT_FALSE(fs::exists(dir / "x.gmbf") || fs::exists(dir / "y.gmbf"));
}

TEST(TrainCommand, DisplacementsTakeTheirOwnLambdaAndTrackerInfoSaysSo) {
  const TrainingFiles files = WriteTrainingFiles("cli_train_lambda_d", 4);
  const auto& dir = files.dir;
  const std::string train = fmt::format("train --model {} --data {} {} --lambda 0.5 ", files.model.string(),
                                        files.train_gds.string(), kSmallTraining);
  const CliRun run = RunCli(train + "--lambda-displacement 5 --out " + (dir / "t.gmbf").string());
  ASSERT_EQ(run.status, 0) << run.output;
  const TrainedTracker tracker = ReadTrackerFile(dir / "t.gmbf", ReadFaceModel(files.model));
  EXPECT_EQ(tracker.cascade.options().stage.displacement_ridge_lambda, 5.0);
  EXPECT_EQ(tracker.cascade.options().stage.ridge_lambda, 0.5);
  const CliRun info =
      RunCli(fmt::format("tracker-info {} --json {}", (dir / "t.gmbf").string(), (dir / "info.json").string()));
  ASSERT_EQ(info.status, 0) << info.output;
  EXPECT_NE(info.output.find("ridge λ:         0.5, D's own 5"), std::string::npos) << info.output;
  EXPECT_EQ(nlohmann::json::parse(ReadText(dir / "info.json"))["displacement_ridge_lambda"], 5.0);
  // Not with λ candidates, and not for ESR.
  const CliRun with_candidates =
      RunCli(fmt::format("train --model {} --data {} --validation {} {} --lambda 1,3 "
                         "--lambda-displacement 5 --out {}",
                         files.model.string(), files.train_gds.string(), files.validation_gds.string(), kSmallTraining,
                         (dir / "c.gmbf").string()));
  EXPECT_EQ(with_candidates.status, 1) << with_candidates.output;
  EXPECT_NE(with_candidates.output.find("needs one ridge λ, not 2 candidates"), std::string::npos)
      << with_candidates.output;
  const CliRun esr =
      RunCli(fmt::format("train --model {} --data {} {} --regressor esr --lambda-displacement 5 --out {}",
                         files.model.string(), files.train_gds.string(), kSmallTraining, (dir / "e.gmbf").string()));
  EXPECT_EQ(esr.status, 1) << esr.output;
  EXPECT_NE(esr.output.find("not to ESR"), std::string::npos) << esr.output;
  EXPECT_FALSE(fs::exists(dir / "c.gmbf"));
  EXPECT_FALSE(fs::exists(dir / "e.gmbf"));
}

TEST(TrainCommand, ChoosesLambdaOnTheValidationSetAndLogsIt) {
  const TrainingFiles files = WriteTrainingFiles("cli_train_lambda", 3);
  const auto& dir = files.dir;
  const FaceModel model = ReadFaceModel(files.model);
  const auto& validation_gds = files.validation_gds;
  const std::string common = fmt::format("train --model {} --data {} {} --out {}", files.model.string(),
                                         files.train_gds.string(), kSmallTraining, (dir / "t.gmbf").string());
  const CliRun run = RunCli(common + fmt::format(" --validation {} --lambda 0.01,1,100 --log {}",
                                                 validation_gds.string(), (dir / "stages.csv").string()));
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("ridge λ per stage, chosen on"), std::string::npos) << run.output;
  const TrainedTracker tracker = ReadTrackerFile(dir / "t.gmbf", model);
  ASSERT_EQ(tracker.training.stage_ridge_lambdas.size(), 2u);
  const std::vector<double> candidates{0.01, 1, 100};
  EXPECT_EQ(tracker.cascade.options().stage.ridge_lambda_candidates, candidates);
  // The CSV's ridge_lambda column holds each stage's choice.
  std::istringstream csv(ReadText(dir / "stages.csv"));
  std::string header, line;
  std::getline(csv, header);
  std::vector<std::string> columns;
  for (std::istringstream fields(header); std::getline(fields, line, ',');) columns.push_back(line);
  const size_t lambda_column = std::find(columns.begin(), columns.end(), "ridge_lambda") - columns.begin();
  ASSERT_LT(lambda_column, columns.size()) << header;
  std::getline(csv, line);  // stage 0: no λ
  for (int s = 0; s < 2; ++s) {
    ASSERT_TRUE(std::getline(csv, line));
    std::vector<std::string> fields;
    for (std::istringstream row(line); std::getline(row, header, ',');) fields.push_back(header);
    ASSERT_GT(fields.size(), lambda_column) << line;
    EXPECT_DOUBLE_EQ(std::stod(fields[lambda_column]), tracker.training.stage_ridge_lambdas[s]) << line;
  }

  // tracker-info reports the candidates and every stage's λ, as text and JSON.
  const CliRun info =
      RunCli(fmt::format("tracker-info {} --json {}", (dir / "t.gmbf").string(), (dir / "info.json").string()));
  ASSERT_EQ(info.status, 0) << info.output;
  EXPECT_NE(info.output.find("chosen per stage on validation data from 0.01, 1, 100: "), std::string::npos)
      << info.output;
  const nlohmann::json description = nlohmann::json::parse(ReadText(dir / "info.json"));
  EXPECT_EQ(description["regressor"], "gombf");
  EXPECT_EQ(description["stages_trained"], 2);
  EXPECT_EQ(description["ferns_per_stage"], 32);
  EXPECT_EQ(description["ridge_lambda_candidates"].get<std::vector<double>>(), candidates);
  EXPECT_EQ(description["ridge_lambda_per_stage"].get<std::vector<double>>(), tracker.training.stage_ridge_lambdas);
  EXPECT_EQ(description["training_images"], 24);
  const CliRun not_a_tracker = RunCli("tracker-info " + files.model.string());
  EXPECT_EQ(not_a_tracker.status, 1) << not_a_tracker.output;
  EXPECT_NE(not_a_tracker.output.find("face.gfm"), std::string::npos) << not_a_tracker.output;

  const auto expect_error = [&](const std::string& options, const std::string& named) {
    const CliRun bad = RunCli(common + " " + options);
    EXPECT_NE(bad.status, 0) << options << "\n" << bad.output;  // 1, or 105 for a parse-time range check
    EXPECT_NE(bad.output.find(named), std::string::npos) << options << "\n" << bad.output;
  };
  expect_error("--lambda 1,3", "give --validation");
  expect_error("--lambda 1,x --validation " + validation_gds.string(), "--lambda: in '1,x': 'x' is not a number");
  expect_error("--lambda 0", "--lambda: in '0': 0 is not in (0,");
  expect_error("--regressor esr --lambda 1,3 --validation " + validation_gds.string(), "ESR has no ridge step");
}

// A bench stage problem that trains in well under a second.
const std::string kSmallBenchStage =
    "bench stage --samples 3000 --test-samples 400 --features 48 --expressions 4 --depth 3 --ferns 32 "
    "--ferns-per-modality 8 --predict-rounds 1 --threads 2";

TEST(BenchStageCommand, TimesBothKindsAndChoosesLambdaOnAValidationProblem) {
  const CliRun run = RunCli(kSmallBenchStage + " --lambda-candidates 0.01,1,100");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("gombf/esr training time ratio"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("λ chosen on 400 validation samples"), std::string::npos) << run.output;
  const CliRun bad = RunCli(kSmallBenchStage + " --lambda-candidates 1,,2");
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.output.find("'' is not a positive number"), std::string::npos) << bad.output;
}

TEST(BenchStageCommand, EsrThreadsApplyToTheEsrStageOnly) {
  // The paper's setting: a sequential ESR against GoMBF's modules on every thread.
  const CliRun apart = RunCli(kSmallBenchStage + " --esr-threads 1");
  ASSERT_EQ(apart.status, 0) << apart.output;
  EXPECT_NE(apart.output.find("gombf K = 32, 2 thread(s): train"), std::string::npos) << apart.output;
  EXPECT_NE(apart.output.find("esr K = 32, 1 thread(s): train"), std::string::npos) << apart.output;
  EXPECT_NE(apart.output.find("(ESR on 1 thread(s), --esr-threads)"), std::string::npos) << apart.output;
  const CliRun together = RunCli(kSmallBenchStage);
  ASSERT_EQ(together.status, 0) << together.output;
  EXPECT_NE(together.output.find("esr K = 32, 2 thread(s): train"), std::string::npos) << together.output;
  EXPECT_EQ(together.output.find("--esr-threads)"), std::string::npos) << together.output;
}

}  // namespace
}  // namespace gombf
