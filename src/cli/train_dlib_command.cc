// `gombf train-dlib`: dlib's 68-point shape predictor (Kazemi & Sullivan ERT) trained on gombf's training
// split of annotated face folders — the fair "dlib per frame" baseline of the tracking benchmark
// (fitting/shape_predictor_training.h) — and `gombf eval-dlib`: predictors on the hold-out stills from
// the benchmark's Haar-convention box.
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#include "cli/command_registry.h"
#include "cli/output_options.h"
#include "cli/list_options.h"
#include "cli/option_ranges.h"
#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/markdown_table.h"
#include "gombf/fitting/shape_predictor_training.h"

namespace gombf::cli {

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> FaceFolders(const std::vector<std::string>& items, const char* command) {
  std::vector<fs::path> folders;
  for (const auto& item : items)
    for (const auto& folder : SplitCommaList(item)) {
      GOMBF_CHECK(fs::is_directory(folder), "{}: --faces {}: not a folder", command, folder);
      folders.emplace_back(folder);
    }
  GOMBF_CHECK(!folders.empty(), "{}: give --faces DIR[,DIR]", command);
  return folders;
}

struct TrainDlibArgs {
  std::vector<std::string> faces;
  std::string out;
  bool no_mirror = false, include_holdout = false, quiet = false;
  std::string boxes = "haar";
  ShapePredictorTrainingOptions options;
};

// The library names an option by its field; the user typed a flag.
void ValidateWithFlagNames(const ShapePredictorTrainingOptions& options) {
  static const std::pair<const char*, const char*> kFlags[] = {
      {"cascade_depth ", "--cascade-depth "},
      {"num_trees_per_cascade_level ", "--trees "},
      {"tree_depth ", "--tree-depth "},
      {"nu ", "--nu "},
      {"oversampling_amount ", "--oversampling "},
      {"feature_pool_size ", "--feature-pool "},
      {"lambda ", "--lambda "},
      {"num_test_splits ", "--test-splits "},
      {"feature_pool_region_padding ", "--padding "},
      {"threads ", "--threads "},
      {"limit ", "--limit "},
  };
  try {
    options.Validate();
  } catch (const Error& e) {
    std::string message = e.what();
    const std::string prefix = "shape predictor training: ";
    if (message.rfind(prefix, 0) == 0) {
      message = message.substr(prefix.size());
      for (const auto& [field, flag] : kFlags)
        if (message.rfind(field, 0) == 0) {
          message = flag + message.substr(std::string(field).size());
          break;
        }
    }
    Fail("train-dlib: {}", message);
  }
}

void RunTrainDlib(const TrainDlibArgs& args) {
  CheckOutputFile(args.out, "--out", InputPaths({args.faces}));
  ShapePredictorTrainingOptions options = args.options;
  options.face_folders = FaceFolders(args.faces, "train-dlib");
  options.mirror = !args.no_mirror;
  options.exclude_holdout = !args.include_holdout;
  options.progress = !args.quiet;
  options.boxes = args.boxes == "annotation" ? TrainingBoxSource::kAnnotation : TrainingBoxSource::kHaarElseAnnotation;
  ValidateWithFlagNames(options);
  GOMBF_CHECK(fs::path(args.out).extension() == ".dat", "train-dlib: --out {} should end in .dat (dlib's format)",
              args.out);
  const ShapePredictorTrainingSummary summary = TrainShapePredictor(options, args.out);
  std::fputs(FormatTrainingSummary(summary).c_str(), stdout);
}

struct EvalDlibArgs {
  std::vector<std::string> faces, predictors;
  std::string which = "holdout", box = "annotation", json, csv;
  double eye_px = 0;
  int threads = 0;
};

std::string Figure(double value) { return std::isfinite(value) ? fmt::format("{:.4f}", value) : "–"; }

void RunEvalDlib(const EvalDlibArgs& args) {
  const auto inputs = InputPaths({args.faces, args.predictors});
  if (!args.json.empty()) CheckOutputFile(args.json, "--json", inputs);
  if (!args.csv.empty()) CheckOutputFile(args.csv, "--csv", InputPaths({args.faces, args.predictors, {args.json}}));
  const std::vector<fs::path> folders = FaceFolders(args.faces, "eval-dlib");
  GOMBF_CHECK(args.threads >= 0, "eval-dlib: --threads {} must be 0 (all cores) or positive", args.threads);
  StillEvaluationOptions still;
  still.selection = args.which == "holdout"    ? HoldoutSelection::kHoldoutOnly
                    : args.which == "training" ? HoldoutSelection::kTrainingOnly
                                               : HoldoutSelection::kAll;
  still.box = args.box == "haar" ? StillBox::kHaar : StillBox::kFromAnnotation;
  still.eye_distance_px = args.eye_px;
  still.threads = args.threads;
  GOMBF_CHECK(args.eye_px == 0 || (args.eye_px >= 10 && args.eye_px <= 1000),
              "eval-dlib: --eye-px {} must be 0 (as is) or in 10..1000", args.eye_px);
  std::vector<std::string> paths;
  for (const auto& item : args.predictors)
    for (const auto& path : SplitCommaList(item)) paths.push_back(path);
  if (paths.empty()) paths.push_back(DefaultShapePredictorPath().string());
  // Every file loads before any evaluation, so a bad one fails at once.
  std::vector<std::unique_ptr<LandmarkDetector>> predictors;
  for (const auto& path : paths) {
    GOMBF_CHECK(fs::is_regular_file(path), "eval-dlib: --predictor {}: file not found", path);
    predictors.push_back(std::make_unique<LandmarkDetector>(path));
  }
  const std::string title = fmt::format(
      "# dlib shape predictors on stills ({} faces{}), box = {}\n\n",
      args.which == "holdout"    ? "hold-out"
      : args.which == "training" ? "training-split"
                                 : "all",
      args.eye_px > 0 ? fmt::format(", resized to an outer-eye distance of {} px", args.eye_px) : "",
      args.box == "haar" ? "the Haar detection on the annotated face, DlibBoxFromHaarBox (faces Haar misses left out)"
                         : "DlibBoxFromLandmarks(annotation)");
  nlohmann::json json = {
      {"selection", args.which}, {"box", args.box}, {"eye_px", args.eye_px}, {"predictors", nlohmann::json::array()}};
  std::string csv = "predictor,image,error_66,error_68\n";
  std::vector<std::vector<std::string>> rows;
  for (size_t p = 0; p < paths.size(); ++p) {
    const std::string name =
        fs::path(paths[p]) == DefaultShapePredictorPath() ? "dlib (shipped)" : fs::path(paths[p]).stem().string();
    nlohmann::json entry = {{"name", name}, {"file", paths[p]}, {"folders", nlohmann::json::array()}};
    auto add = [&](const std::string& label, const StillEvaluation& e) {
      rows.push_back({name, label, std::to_string(e.faces.size()), Figure(e.mean_66), Figure(e.median_66),
                      Figure(e.mean_68), Figure(e.median_68)});
      auto number = [](double v) -> nlohmann::json { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
      nlohmann::json skipped = nlohmann::json::array();
      for (const auto& s : e.skipped) skipped.push_back({{"image", s.image.string()}, {"reason", s.reason}});
      entry["folders"].push_back({{"folder", label},
                                  {"faces", e.faces.size()},
                                  {"haar_misses", e.haar_misses},
                                  {"mean_66", number(e.mean_66)},
                                  {"median_66", number(e.median_66)},
                                  {"mean_68", number(e.mean_68)},
                                  {"median_68", number(e.median_68)},
                                  {"skipped", skipped}});
      if (e.haar_misses > 0)
        std::fprintf(stderr, "eval-dlib: %s, %s: Haar found no face on %zu faces (left out)\n", name.c_str(),
                     label.c_str(), e.haar_misses);
      for (const auto& s : e.skipped)
        if (s.reason.rfind("no Haar face", 0) != 0)
          std::fprintf(stderr, "eval-dlib: skipped %s: %s\n", s.image.string().c_str(), s.reason.c_str());
    };
    if (!args.csv.empty()) {
      const StillEvaluation e = EvaluateShapePredictorOnStills(*predictors[p], folders, still);
      for (const auto& face : e.faces)
        csv += fmt::format("{},{},{:.6f},{:.6f}\n", name, face.image.string(), face.error_66, face.error_68);
    }
    for (const auto& folder : folders)
      add(folder.filename().empty() ? folder.parent_path().filename().string() : folder.filename().string(),
          EvaluateShapePredictorOnStills(*predictors[p], {folder}, still));
    if (folders.size() > 1) add("all", EvaluateShapePredictorOnStills(*predictors[p], folders, still));
    json["predictors"].push_back(std::move(entry));
  }
  const std::string table =
      title +
      MarkdownTable({"predictor", "folder", "faces", "mean (66)", "median (66)", "mean (68)", "median (68)"}, rows,
                    MarkdownAlignment::kLeft) +
      "\nError = mean point-to-point distance / outer-eye distance (points 37 and 46); 66 points leave out the inner "
      "mouth corners 61 and 65.\n";
  std::fputs(table.c_str(), stdout);
  if (!args.json.empty()) WriteTextFileAtomically(args.json, json.dump(2) + "\n");
  if (!args.csv.empty()) WriteTextFileAtomically(args.csv, csv);
}

const CommandRegistration registration(57, [](CLI::App& app) {
  auto train = std::make_shared<TrainDlibArgs>();
  CLI::App* cmd = app.add_subcommand(
      "train-dlib",
      "Train dlib's 68-point shape predictor (Kazemi & Sullivan ERT, dlib's defaults) on annotated face folders, the "
      "fixed hold-out left out and each face also mirrored: the fair dlib baseline of the tracking benchmark");
  cmd->add_option("--faces", train->faces, "Annotated face folders (image + .pts): DIR,DIR or repeated")->required();
  cmd->add_option("--out", train->out, "Output predictor (.dat, dlib's format; written atomically)")->required();
  cmd->add_flag("--no-mirror", train->no_mirror, "Do not add each face flipped left-right");
  cmd->add_flag("--include-holdout", train->include_holdout,
                "Also train on the fixed hold-out (IsHeldOutImage: the faces the benchmark is made from)");
  cmd->add_option("--boxes", train->boxes,
                  "Training boxes: haar (the Haar detection on the face through DlibBoxFromHaarBox, as track-vs-dlib "
                  "gives dlib, else the annotation's) or annotation (DlibBoxFromLandmarks for every face)")
      ->check(CLI::IsMember({"haar", "annotation"}))
      ->capture_default_str();
  ShapePredictorTrainingOptions& o = train->options;
  cmd->add_option("--cascade-depth", o.cascade_depth, "Cascade levels")
      ->check(IntegerIn(1, 100))
      ->capture_default_str();
  cmd->add_option("--trees", o.num_trees_per_cascade_level, "Regression trees per cascade level")
      ->check(IntegerIn(1, 100000))
      ->capture_default_str();
  cmd->add_option("--tree-depth", o.tree_depth, "Depth of each tree")->check(IntegerIn(1, 12))->capture_default_str();
  cmd->add_option("--nu", o.nu, "Shrinkage (0, 1]")->check(PositiveUpTo(1))->capture_default_str();
  cmd->add_option("--oversampling", o.oversampling_amount, "Random start shapes per training sample")
      ->check(IntegerIn(1, 1000))
      ->capture_default_str();
  cmd->add_option("--feature-pool", o.feature_pool_size, "Pixels sampled per cascade level")
      ->check(IntegerIn(2, 100000))
      ->capture_default_str();
  cmd->add_option("--lambda", o.lambda, "Prior on the distance between a split's two pixels")
      ->check(PositiveUpTo(1e6))
      ->capture_default_str();
  cmd->add_option("--test-splits", o.num_test_splits, "Random splits tried per node")
      ->check(IntegerIn(1, 100000))
      ->capture_default_str();
  cmd->add_option("--padding", o.feature_pool_region_padding, "Feature pool region padding (> -0.5)")
      ->check(NumberIn(-0.499, 100))
      ->capture_default_str();
  AddThreadsOption(cmd, o.threads, "Threads (0: all cores)");
  cmd->add_option("--seed", o.seed, "dlib's random seed")->check(Seed())->capture_default_str();
  cmd->add_option("--limit", o.limit, "Per folder, only the first N faces (after the hold-out; 0: all)")
      ->check(IntegerIn(0, 100000000));
  cmd->add_flag("-q,--quiet", train->quiet, "No progress output");
  cmd->callback([train] { RunTrainDlib(*train); });
});

// After `track` (60): the help lists the evaluation group after the tracking one.
const CommandRegistration evaluation_registration(62, [](CLI::App& app) {
  auto eval = std::make_shared<EvalDlibArgs>();
  CLI::App* ev = app.add_subcommand(
      "eval-dlib",
      "dlib shape predictors on the stills of annotated face folders (default: the fixed hold-out), each face from "
      "the box the Haar convention gives for its annotation: mean and median 66- and 68-point error");
  ev->add_option("--faces", eval->faces, "Annotated face folders (image + .pts): DIR,DIR or repeated")->required();
  ev->add_option("--predictor", eval->predictors,
                 "Predictors (.dat): A.dat,B.dat or repeated (default: the shipped model)");
  ev->add_option("--faces-part", eval->which, "holdout (IsHeldOutImage), training (the rest) or all")
      ->check(CLI::IsMember({"holdout", "training", "all"}))
      ->capture_default_str();
  ev->add_option(
        "--box", eval->box,
        "annotation: DlibBoxFromLandmarks (the Haar convention, no detector scatter); haar: the Haar detection on "
        "the face, as track-vs-dlib on every frame")
      ->check(CLI::IsMember({"annotation", "haar"}))
      ->capture_default_str();
  ev->add_option(
        "--eye-px", eval->eye_px,
        "Resize each image so the outer-eye distance is this (e.g. 70: the benchmark's webcam scale; 0: as is)")
      ->check(NumberIn(0, 1000));
  AddThreadsOption(ev, eval->threads, "Threads (0: all cores; the figures do not depend on it)");
  ev->add_option("--json", eval->json, "Also write the figures as JSON");
  ev->add_option("--csv", eval->csv, "Also write every face's errors (predictor,image,error_66,error_68)");
  ev->callback([eval] { RunEvalDlib(*eval); });
});

}  // namespace

}  // namespace gombf::cli
