// `gombf train` end to end on a tiny procedural set: tracker, CSV log, plot, --resume, bad inputs; and
// `gombf bench predict` on the tracker it trains.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "gombf/model/model_file.h"
#include "gombf/regression/procedural_faces.h"
#include "gombf/regression/tracker_file.h"
#include "cli_run.h"
#include "test_support.h"

namespace gombf {
namespace {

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

TEST(TrainCommand, TrainsLogsPlotsAndRefusesAnotherModel) {
  const auto dir = testing::ScratchDir("cli_train");
  const FaceModel model = ProceduralFaceModel();
  WriteFaceModel(dir / "face.gfm", model);
  ProceduralSet train = MakeProceduralSet(model, 24, 1, 112, 112, "train");
  ProceduralSet validation = MakeProceduralSet(model, 8, 2, 112, 112, "validation");
  const auto train_gds = WriteProceduralSet(train, dir / "train", "train");
  const auto validation_gds = WriteProceduralSet(validation, dir / "validation", "validation");
  const std::string rest = fmt::format(
      " --data {} --validation {} --stages 2 --ferns 8 --depth 3 --features 120 --starts 6,3,3 --threads 2 --out {}",
      train_gds.string(), validation_gds.string(), (dir / "t.gmbf").string());
  const std::string common = "train --model " + (dir / "face.gfm").string() + rest;
  const CliRun run = RunCli(common + fmt::format(" --log {} --plot {}", (dir / "stages.csv").string(),
                                             (dir / "convergence.png").string()));
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("stage  2: train error"), std::string::npos) << run.output;
  const Tracker tracker = ReadTrackerFile(dir / "t.gmbf", model);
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
  const CliRun bad_plot = RunCli(fmt::format("train-plot --log {} --out {}", (dir / "face.gfm").string(),
                                             (dir / "bad.png").string()));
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
  const CliRun bad_threads = RunCli(fmt::format("bench predict --model {} --tracker {} --data {} --threads 1,x",
                                                (dir / "face.gfm").string(), (dir / "t.gmbf").string(),
                                                validation_gds.string()));
  EXPECT_EQ(bad_threads.status, 1) << bad_threads.output;
  EXPECT_NE(bad_threads.output.find("'x' is not a thread count"), std::string::npos) << bad_threads.output;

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

}  // namespace
}  // namespace gombf
