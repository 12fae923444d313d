// `gombf train-dlib` and `gombf eval-dlib` end to end: a tiny predictor on a few HELEN faces, the
// evaluation on it, and bad inputs (one message naming the option, exit 1).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "gombf/io/face_folder.h"
#include "gombf/io/training_set.h"
#include "cli_run.h"
#include "test_support.h"

namespace gombf {
namespace {

namespace fs = std::filesystem;

TEST(TrainDlibCommand, BadInputsAreNamed) {
  const fs::path dir = testing::ScratchDir("train_dlib_bad");
  const auto expect_error = [&](const std::string& arguments, const std::string& named) {
    const testing::CliResult run = testing::RunGombf(arguments);
    EXPECT_EQ(run.status, 1) << arguments << "\n" << run.output;
    EXPECT_NE(run.output.find(named), std::string::npos) << arguments << "\n" << run.output;
  };
  const std::string out = (dir / "p.dat").string();
  expect_error(fmt::format("train-dlib --faces {} --out {}", (dir / "absent").string(), out),
               "train-dlib: --faces " + (dir / "absent").string() + ": not a folder");
  // Numeric options are range-checked while the command line is parsed (cli/option_ranges.h: exit 105).
  const auto expect_range_error = [&](const std::string& options, const std::string& named) {
    const testing::CliResult run =
        testing::RunGombf(fmt::format("train-dlib --faces {} --out {} {}", dir.string(), out, options));
    EXPECT_EQ(run.status, 105) << options << "\n" << run.output;
    EXPECT_NE(run.output.find(named), std::string::npos) << options << "\n" << run.output;
  };
  expect_range_error("--tree-depth 0", "--tree-depth: 0 is not in [1, 12]");
  expect_range_error("--nu 2", "--nu");
  expect_range_error("--oversampling 0", "--oversampling: 0 is not in [1, 1000]");
  expect_range_error("--threads 100000", "--threads");
  expect_range_error("--trees 2.5", "--trees");
  expect_error(fmt::format("train-dlib --faces {} --out {}", dir.string(), (dir / "p.txt").string()),
               "should end in .dat");
  expect_error(fmt::format("train-dlib --faces {} --out {}", dir.string(), out), "no usable face in");
  expect_error(fmt::format("eval-dlib --faces {} --predictor {}", dir.string(), (dir / "none.dat").string()),
               "eval-dlib: --predictor " + (dir / "none.dat").string() + ": file not found");
  EXPECT_FALSE(fs::exists(out));
}

TEST(TrainDlibCommand, TrainsAndEvaluatesATinyPredictor) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const fs::path dir = testing::ScratchDir("train_dlib");
  const fs::path faces = dir / "faces";
  fs::create_directories(faces);
  const auto listing = ListFaceFolder(helen);
  size_t held_out = 0;
  for (int i = 0; i < 15; ++i) {
    fs::copy_file(listing.faces[i].image, faces / listing.faces[i].image.filename());
    fs::copy_file(listing.faces[i].pts, faces / listing.faces[i].pts.filename());
    held_out += IsHeldOutImage(listing.faces[i].image);
  }
  const fs::path out = dir / "tiny.dat";
  const testing::CliResult run = testing::RunGombf(fmt::format(
      "train-dlib --faces {} --out {} --cascade-depth 3 --trees 10 --tree-depth 3 --oversampling 3 --threads 2 --quiet",
      faces.string(), out.string()));
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find(fmt::format("held out (left out): {}\n", held_out)), std::string::npos) << run.output;
  EXPECT_NE(run.output.find(fmt::format("training samples: {}\n", 2 * (15 - held_out))), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find(" from the Haar detection, "), std::string::npos) << run.output;
  ASSERT_TRUE(fs::is_regular_file(out));

  const fs::path json_path = dir / "eval.json", csv_path = dir / "eval.csv";
  const testing::CliResult eval =
      testing::RunGombf(fmt::format("eval-dlib --faces {} --predictor {} --faces-part all --json {} --csv {}",
                                    faces.string(), out.string(), json_path.string(), csv_path.string()));
  ASSERT_EQ(eval.status, 0) << eval.output;
  EXPECT_NE(eval.output.find("| tiny | faces | 15 |"), std::string::npos) << eval.output;
  std::ifstream in(json_path);
  const nlohmann::json json = nlohmann::json::parse(in);
  ASSERT_EQ(json["predictors"].size(), 1u);
  EXPECT_EQ(json["predictors"][0]["name"], "tiny");
  EXPECT_EQ(json["predictors"][0]["folders"][0]["faces"], 15);
  EXPECT_LT(json["predictors"][0]["folders"][0]["median_66"].get<double>(), 0.15);
  std::ifstream csv(csv_path);
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 16);
}

}  // namespace
}  // namespace gombf
