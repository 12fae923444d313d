// `gombf train`: trains a GoMBF-Cascade (or the ESR baseline) tracker from labelled .gds sets, with a
// checkpoint after every stage, --resume, a per-stage CSV log and a convergence plot (paper Fig. 5).
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <omp.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "cli/cascade_options.h"
#include "cli/command_registry.h"
#include "cli/output_options.h"
#include "cli/option_ranges.h"
#include "cli/list_options.h"
#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/core/stopwatch.h"
#include "gombf/io/plot.h"
#include "gombf/io/training_set.h"
#include "gombf/model/model_file.h"
#include "gombf/regression/cascade_trainer.h"
#include "gombf/regression/tracker_file.h"
#include "gombf/regression/training_views.h"

namespace gombf::cli {

namespace {

struct TrainArguments {
  std::string model, data, validation, out, log, plot;
  CascadeOptions cascade;  // the flags of cli/cascade_options.h write into these
  CascadeFlags cascade_flags;
  ScaledViewOptions views;
  ScaledViewFlags view_flags;
  PhotometricViewOptions photometric;
  int max_images = 0;
  bool resume = false, exclude_holdout = false, validation_holdout = false;
};

// The samples of `set` whose image is (or is not) in the fixed hold-out (io/training_set.h).
TrainingSet HoldOutPart(const TrainingSet& set, bool held_out) {
  TrainingSet part = set;
  part.samples.clear();
  for (const auto& sample : set.samples)
    if (IsHeldOutImage(sample.image) == held_out) part.samples.push_back(sample);
  return part;
}

std::string FormatNumber(double value) { return std::isfinite(value) ? fmt::format("{:.6g}", value) : ""; }

std::string CsvLog(const std::vector<StageLog>& logs) {
  std::string csv =
      "stage,train_error_mean,train_error_median,validation_error_mean,validation_error_median,"
      "train_rmse_expression,train_rmse_rotation_deg,train_rmse_translation_cm,train_rmse_displacement_px,"
      "validation_rmse_expression,validation_rmse_rotation_deg,validation_rmse_translation_cm,"
      "validation_rmse_displacement_px,seconds_features,seconds_regressor,seconds_apply,"
      "stage_fit_rmse_ferns,stage_fit_rmse,seconds_ferns,seconds_global,ridge_lambda,"
      "validation_stage_error_ferns,validation_stage_error\n";
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& log : logs) {
    const auto& v = log.validation;
    csv += fmt::format("{},{},{},{},{}", log.stage, FormatNumber(log.training.landmark_error_mean),
                       FormatNumber(log.training.landmark_error_median), FormatNumber(v ? v->landmark_error_mean : nan),
                       FormatNumber(v ? v->landmark_error_median : nan));
    for (double r : log.training.rmse) csv += "," + FormatNumber(r);
    for (int k = 0; k < 4; ++k) csv += "," + FormatNumber(v ? v->rmse[k] : nan);
    const bool trained = log.seconds_regressor > 0;
    const bool scored = trained && v;
    csv += fmt::format(
        ",{},{},{},{},{},{},{},{},{},{}\n", FormatNumber(log.seconds_features), FormatNumber(log.seconds_regressor),
        FormatNumber(log.seconds_apply), FormatNumber(trained ? log.report.training_rmse_before_global : nan),
        FormatNumber(trained ? log.report.training_rmse : nan), FormatNumber(trained ? log.report.seconds_ferns : nan),
        FormatNumber(trained ? log.report.seconds_global : nan),
        FormatNumber(trained && log.report.ridge_lambda > 0 ? log.report.ridge_lambda : nan),
        FormatNumber(scored ? log.report.validation_error_before_global : nan),
        FormatNumber(scored ? log.report.validation_error : nan));
  }
  return csv;
}

void WriteConvergencePlot(const std::filesystem::path& png, const std::vector<StageLog>& logs,
                          const std::string& regressor) {
  LinePlot plot;
  plot.title = fmt::format("{} training convergence", regressor == "esr" ? "ESR" : "GoMBF-Cascade");
  plot.x_label = "stage";
  plot.y_label = "landmark error (mean, / outer-eye distance)";
  plot.markers = true;
  plot.integer_x_ticks = true;
  plot.legend = "top right";
  PlotSeries train{"training", {}, {}}, validation{"validation", {}, {}};
  for (const auto& log : logs) {
    train.x.push_back(log.stage);
    train.y.push_back(log.training.landmark_error_mean);
    if (log.validation) {
      validation.x.push_back(log.stage);
      validation.y.push_back(log.validation->landmark_error_mean);
    }
  }
  plot.series.push_back(train);
  if (!validation.x.empty()) plot.series.push_back(validation);
  WriteLinePlot(png, plot);
}

// Reads the stage, train and validation mean error columns of a `gombf train --log` CSV.
struct LoggedCurve {
  std::vector<double> stage, train, validation;
};

LoggedCurve ReadLogCsv(const std::filesystem::path& path) {
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  std::stringstream text(std::string(bytes.begin(), bytes.end()));
  std::string line;
  GOMBF_CHECK(std::getline(text, line) && line.rfind("stage,train_error_mean,", 0) == 0,
              "{}: not a `gombf train --log` CSV (the header must start with stage,train_error_mean,)", path.string());
  LoggedCurve curve;
  int line_number = 1;
  while (std::getline(text, line)) {
    ++line_number;
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream row(line);
    std::string cell;
    while (std::getline(row, cell, ',')) cells.push_back(cell);
    GOMBF_CHECK(cells.size() >= 4, "{} line {}: {} columns, expected at least 4", path.string(), line_number,
                cells.size());
    const auto number = [&](const std::string& value) {
      if (value.empty()) return std::numeric_limits<double>::quiet_NaN();
      try {
        return std::stod(value);
      } catch (const std::exception&) {
        Fail("{} line {}: \"{}\" is not a number", path.string(), line_number, value);
      }
    };
    curve.stage.push_back(number(cells[0]));
    curve.train.push_back(number(cells[1]));
    curve.validation.push_back(number(cells[3]));
  }
  GOMBF_CHECK(!curve.stage.empty(), "{}: no stages logged", path.string());
  return curve;
}

void PlotLogs(const std::vector<std::string>& logs, std::vector<std::string> labels, const std::string& png) {
  CheckOutputFile(png, "--out", InputPaths({logs}));
  GOMBF_CHECK(labels.empty() || labels.size() == logs.size(), "train-plot: {} labels for {} logs", labels.size(),
              logs.size());
  LinePlot plot;
  plot.title = "Training convergence (paper Fig. 5)";
  plot.x_label = "stage";
  plot.y_label = "landmark error (mean, / outer-eye distance)";
  plot.markers = true;
  plot.integer_x_ticks = true;
  plot.legend = "top right";
  for (size_t i = 0; i < logs.size(); ++i) {
    const LoggedCurve curve = ReadLogCsv(logs[i]);
    const std::string label = labels.empty() ? std::filesystem::path(logs[i]).stem().string() : labels[i];
    plot.series.push_back({label + " training", curve.stage, curve.train});
    bool any_validation = false;
    for (double v : curve.validation) any_validation |= std::isfinite(v);
    if (any_validation) plot.series.push_back({label + " validation", curve.stage, curve.validation});
  }
  WriteLinePlot(png, plot);
  fmt::print("wrote {}\n", png);
}

void RunTrain(const TrainArguments& args) {
  // --out is rewritten after every stage (a checkpoint that --resume continues, so it may exist), but
  // never one of the inputs; --log and --plot differ from the inputs and from each other.
  const auto inputs = InputPaths({{args.model, args.data, args.validation}});
  CheckOutputFile(args.out, "--out", inputs);
  auto inputs_and_out = inputs;
  inputs_and_out.emplace_back(args.out);
  if (!args.log.empty()) CheckOutputFile(args.log, "--log", inputs_and_out);
  inputs_and_out.emplace_back(args.log);
  if (!args.plot.empty()) CheckOutputFile(args.plot, "--plot", inputs_and_out);
  if (args.cascade.threads > 0) omp_set_num_threads(args.cascade.threads);
  const FaceModel model = ReadFaceModel(args.model);
  const std::vector<std::string> data_files = SplitCommaList(args.data);
  GOMBF_CHECK(!data_files.empty(), "train: --data names no .gds file");
  std::vector<std::filesystem::path> data_paths(data_files.begin(), data_files.end());
  TrainingSet training = ReadTrainingSets(data_paths);
  GOMBF_CHECK(training.model_fingerprint == model.Fingerprint(),
              "train: {} was labelled with face model {:016x}, but --model {} is {:016x}", args.data,
              training.model_fingerprint, args.model, model.Fingerprint());
  GOMBF_CHECK(!(args.validation_holdout && !args.validation.empty()),
              "train: give --validation FILE or --validation-holdout, not both");
  std::optional<TrainingSet> validation;
  if (!args.validation.empty()) validation = WithCommonPixelOrigin(ReadTrainingSet(args.validation));
  if (args.validation_holdout) validation = HoldOutPart(training, true);
  if (args.exclude_holdout || args.validation_holdout) {
    const size_t before = training.samples.size();
    training = HoldOutPart(training, false);
    fmt::print("hold-out: {} of {} samples left out of training{}\n", before - training.samples.size(), before,
               args.validation_holdout ? " (they are the validation set)" : "");
  }
  GOMBF_CHECK(training.samples.size() >= 2, "train: {} training samples left (at least 2 needed)",
              training.samples.size());
  if (validation) {
    GOMBF_CHECK(!validation->samples.empty(), "train: the validation set is empty");
    if (validation->samples.front().pixel_origin != training.samples.front().pixel_origin)
      for (auto& sample : validation->samples) sample = WithPixelOrigin(sample, training.samples.front().pixel_origin);
  }
  if (args.max_images > 0 && static_cast<int>(training.samples.size()) > args.max_images)
    training.samples.resize(args.max_images);
  if (!args.view_flags.none) {
    ScaledViewOptions views = args.views;
    args.view_flags.Apply(views, args.cascade.seed, "train");
    const size_t before = training.samples.size();
    training = AddScaledViews(training, views);
    fmt::print("scaled views: {} samples → {} (outer-eye distance {:g}–{:g} px, {} per sample)\n", before,
               training.samples.size(), views.min_eye_px, views.max_eye_px,
               views.copies == 0 ? "replacing each" : fmt::format("{} more", views.copies));
  }

  CascadeOptions options = args.cascade;
  args.cascade_flags.Apply(options, "train");
  GOMBF_CHECK(options.stage.ridge_lambda_candidates.empty() || !args.validation.empty(),
              "train: --lambda {} chooses λ on validation data: give --validation", args.cascade_flags.lambda);
  options.Validate();

  std::optional<TrainedTracker> checkpoint;
  if (args.resume) {
    GOMBF_CHECK(std::filesystem::exists(args.out), "train: --resume, but {} does not exist", args.out);
    checkpoint = ReadTrackerFile(args.out, model);
    if (checkpoint->complete()) {
      fmt::print("{} already has all {} stages; nothing to resume\n", args.out, checkpoint->cascade.num_stages());
      return;
    }
    fmt::print("resuming {} after stage {} of {}\n", args.out, checkpoint->cascade.num_stages(),
               checkpoint->training.stages_planned);
  }

  PhotometricViewOptions photometric = args.photometric;
  photometric.seed = args.cascade.seed;
  if (photometric.active())
    fmt::print(
        "photometric views: {:g}% of the {} training views degraded (contrast ±{:g}, blur σ ≤ {:g} px, noise σ ≤ "
        "{:g}, JPEG quality ≥ {})\n",
        100 * photometric.share, training.samples.size(), photometric.max_contrast_change, photometric.max_blur_sigma,
        photometric.max_noise_sigma, photometric.min_jpeg_quality);
  const LabelledImages training_images = LoadGreyImages(training, true, &photometric);
  std::optional<LabelledImages> validation_images;
  if (validation) validation_images = LoadGreyImages(*validation, true);

  std::vector<StageLog> logs;
  CascadeTrainerOptions trainer;
  trainer.cascade = options;
  trainer.checkpoint = args.out;
  trainer.data_files = data_files;
  trainer.show_progress = true;
  trainer.should_stop = [] { return InterruptRequested(); };
  trainer.on_stage = [&](const StageLog& log) {
    logs.push_back(log);
    std::string line = fmt::format("stage {:2d}: train error {:.4f} (median {:.4f})", log.stage,
                                   log.training.landmark_error_mean, log.training.landmark_error_median);
    if (log.validation)
      line += fmt::format(", validation {:.4f} (median {:.4f})", log.validation->landmark_error_mean,
                          log.validation->landmark_error_median);
    line += fmt::format("; rmse δ {:.4f} θ {:.2f}° t {:.3f} cm D {:.2f} px", log.training.rmse[0], log.training.rmse[1],
                        log.training.rmse[2], log.training.rmse[3]);
    if (log.seconds_regressor > 0 && !options.stage.ridge_lambda_candidates.empty())
      line += fmt::format("; λ = {:g} (validation landmark error per candidate {:.4f})", log.report.ridge_lambda,
                          fmt::join(log.report.validation_score_per_lambda, " "));
    if (log.seconds_regressor > 0)
      line += fmt::format("; {:.1f} s features, {:.1f} s regressor, {:.1f} s apply", log.seconds_features,
                          log.seconds_regressor, log.seconds_apply);
    fmt::print("{}\n", line);
    std::fflush(stdout);
    if (!args.log.empty()) WriteTextFileAtomically(args.log, CsvLog(logs));
  };
  const Stopwatch clock;
  const TrainedTracker tracker = TrainCascade(model, training_images, validation_images ? &*validation_images : nullptr,
                                              trainer, checkpoint ? &*checkpoint : nullptr);
  const double seconds = clock.WallSeconds();
  if (!args.plot.empty()) WriteConvergencePlot(args.plot, logs, args.cascade_flags.regressor);
  if (!options.stage.ridge_lambda_candidates.empty())
    fmt::print("ridge λ per stage, chosen on {} from {}: {}\n", args.validation, args.cascade_flags.lambda,
               fmt::join(tracker.training.stage_ridge_lambdas, ", "));
  if (tracker.complete()) {
    fmt::print("wrote {} ({} stages, {:.1f} MB) in {:.0f} s\n", args.out, tracker.cascade.num_stages(),
               std::filesystem::file_size(args.out) / 1e6, seconds);
  } else {
    fmt::print("stopped after stage {} of {}; {} holds the checkpoint (continue with --resume)\n",
               tracker.cascade.num_stages(), tracker.training.stages_planned, args.out);
  }
}

const CommandRegistration registration(60, [](CLI::App& app) {
  auto args = std::make_shared<TrainArguments>();
  CLI::App* train = app.add_subcommand("train", "Train a GoMBF-Cascade (or ESR) tracker from labelled .gds sets");
  train->add_option("--model", args->model, "Face model (.gfm) the labels were made with")->required();
  train->add_option("--data", args->data, "Training sets, comma-separated .gds files")->required();
  train->add_option("--validation", args->validation, "A .gds set to report the error on after every stage");
  AddCascadeOptions(train, args->cascade, args->cascade_flags);
  train->add_flag("--exclude-holdout", args->exclude_holdout,
                  "Leave the fixed hold-out faces (about one image in five, by file name) out of --data");
  train->add_flag("--validation-holdout", args->validation_holdout,
                  "Validate on the hold-out faces of --data (and train on the rest) instead of a --validation file");
  AddScaledViewOptions(train, args->views, args->view_flags);
  AddPhotometricViewOptions(train, args->photometric);
  AddThreadsOption(train, args->cascade.threads);
  train->add_option("--out", args->out, "Output tracker (.gmbf), rewritten as a checkpoint after every stage")
      ->required();
  train->add_flag("--resume", args->resume, "Continue the checkpoint in --out (same data and options)");
  train->add_option("--log", args->log, "Per-stage CSV log (training and validation error, RMSE, timings)");
  train->add_option("--plot", args->plot, "PNG convergence plot (landmark error per stage)");
  train->add_option("--max-images", args->max_images, "Use only the first N training images (0: all)")
      ->check(IntegerIn(0, 100000000));
  train->callback([args] { RunTrain(*args); });

  auto logs = std::make_shared<std::vector<std::string>>();
  auto labels = std::make_shared<std::vector<std::string>>();
  auto png = std::make_shared<std::string>();
  CLI::App* plot = app.add_subcommand("train-plot", "Plot the convergence of one or more `gombf train --log` CSVs");
  plot->add_option("--log", *logs, "A per-stage CSV from gombf train (repeat for several runs)")->required();
  plot->add_option("--label", *labels, "Legend name of each --log, in order (default: file names)");
  plot->add_option("--out", *png, "Output PNG")->required();
  plot->callback([=] { PlotLogs(*logs, *labels, *png); });
});

}  // namespace

}  // namespace gombf::cli
