// `gombf bench predict`: the per-frame cost and accuracy of a trained tracker's cascade on labelled
// images, run as the tracker runs it (L starts from the L training expressions nearest the face's
// expression, the pose of a "previous frame" perturbed from the label, D = 0; averaged). Reports the
// time per frame for each thread count (wall and thread CPU), the vector instruction set used, and the
// landmark error before and after the cascade, and — as the baseline measured in the same run — the
// time and error of dlib's shape predictor aligning the same faces (from the box the tracker's
// initialization gives it, one thread).
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <vector>

#include "cli/command_registry.h"
#include "cli/output_options.h"
#include "cli/option_ranges.h"
#include "gombf/core/cpu_time.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/core/random.h"
#include "gombf/core/simd_level.h"
#include "gombf/core/binary_file.h"
#include "gombf/core/stopwatch.h"
#include "gombf/fitting/landmark_detector.h"
#include "gombf/io/training_set.h"
#include "gombf/model/model_file.h"
#include "gombf/regression/cascade_trainer.h"
#include "gombf/regression/training_pairs.h"
#include "gombf/tracking/expression_neighbours.h"
#include "gombf/tracking/tracker.h"

namespace gombf::cli {

namespace {

struct PredictBenchArgs {
  std::string model, tracker, data, threads = "1,2", json;
  std::string dlib_predictor = DefaultShapePredictorPath().string();
  bool dlib_baseline = true;
  int starts = 20;
  int merge_starts_after = TrackerOptions{}.merge_starts_after;  // as the tracker runs the frame by default
  int max_images = 0;
  int rounds = 3;
  double rotation_sigma_deg = 3.0;
  double translation_sigma_cm = 0.5;
  uint64_t seed = 1;
};

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const size_t index = std::min(values.size() - 1, static_cast<size_t>(fraction * (values.size() - 1) + 0.5));
  return values[index];
}

double Mean(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return values.empty() ? 0 : sum / values.size();
}

std::vector<int> ParseThreadCounts(const std::string& text) {
  std::vector<int> counts;
  size_t begin = 0;
  while (begin <= text.size()) {
    const size_t end = std::min(text.find(',', begin), text.size());
    const std::string item = text.substr(begin, end - begin);
    int value = 0;
    try {
      size_t used = 0;
      value = std::stoi(item, &used);
      GOMBF_CHECK(used == item.size(), "");
    } catch (const std::exception&) {
      Fail("bench predict: --threads '{}': '{}' is not a thread count", text, item);
    }
    GOMBF_CHECK(value >= 1 && value <= 256, "bench predict: --threads '{}': {} is not in 1..256", text, value);
    counts.push_back(value);
    begin = end + 1;
  }
  return counts;
}

// One image's problem: its basis, camera, label and the tracker's starts.
struct Frame {
  std::unique_ptr<PersonalizedLandmarkBasis> basis;
  PinholeCamera camera;
  std::vector<MotionVector> starts;
};

void RunPredictBench(const PredictBenchArgs& args) {
  if (!args.json.empty()) CheckOutputFile(args.json, "--json", {args.model, args.tracker, args.data});
  GOMBF_CHECK(args.starts >= 1 && args.starts <= 1000, "bench predict: --starts {} (expected 1..1000)", args.starts);
  GOMBF_CHECK(args.rounds >= 1, "bench predict: --rounds {} (expected >= 1)", args.rounds);
  GOMBF_CHECK(args.max_images >= 0, "bench predict: --images {} (expected >= 0; 0 = all)", args.max_images);
  GOMBF_CHECK(std::isfinite(args.rotation_sigma_deg) && args.rotation_sigma_deg >= 0 &&
                  std::isfinite(args.translation_sigma_cm) && args.translation_sigma_cm >= 0,
              "bench predict: the start perturbation sigmas must be finite and >= 0");
  const std::vector<int> thread_counts = ParseThreadCounts(args.threads);
  const FaceModel model = ReadFaceModel(args.model);
  const TrainedTracker tracker = ReadTrackerFile(args.tracker, model);
  GOMBF_CHECK(tracker.complete(), "bench predict: {} is a checkpoint ({} of {} stages), not a finished tracker",
              args.tracker, tracker.cascade.num_stages(), tracker.training.stages_planned);
  TrainingSet set = ReadTrainingSet(args.data);
  GOMBF_CHECK(set.model_fingerprint == model.Fingerprint(),
              "bench predict: {} was labelled with face model {:016x}, but --model {} is {:016x}", args.data,
              set.model_fingerprint, args.model, model.Fingerprint());
  if (args.max_images > 0 && static_cast<int>(set.samples.size()) > args.max_images)
    set.samples.resize(args.max_images);
  GOMBF_CHECK(!set.samples.empty(), "bench predict: {} has no samples", args.data);
  const LabelledImages images = LoadGreyImages(set, true);
  const LandmarkBasis basis(model);
  const CascadeRegressor& cascade = tracker.cascade;
  const int count = static_cast<int>(set.samples.size());

  // The starts, as the tracker makes them from a previous frame near the label.
  std::vector<Frame> frames(count);
  std::vector<double> start_errors(count);
  for (int i = 0; i < count; ++i) {
    const TrainingSample& sample = set.samples[i];
    Frame& frame = frames[i];
    frame.basis = std::make_unique<PersonalizedLandmarkBasis>(basis, sample.identity);
    frame.camera = sample.camera;
    MotionVector previous = TruthMotion(sample);
    Rng rng(SeedForItem(args.seed, 0x62656e63, i));
    for (int a = 0; a < 3; ++a) previous.rotation()[a] += args.rotation_sigma_deg * M_PI / 180 * StandardNormal(rng);
    for (int a = 0; a < 3; ++a) previous.translation_cm()[a] += args.translation_sigma_cm * StandardNormal(rng);
    previous.displacement_px().setZero();
    const ExpressionNeighbourIndex neighbours(*frame.basis, tracker.training_expressions);
    std::vector<int> nearest;
    neighbours.Nearest(Eigen::VectorXd(previous.expression()), args.starts, nearest);
    for (int k : nearest) {
      MotionVector start = previous;
      start.expression() = neighbours.expressions().col(k);
      frame.starts.push_back(start);
    }
    CascadeRegressor::Workspace workspace;
    start_errors[i] = NormalizedLandmarkError(
        cascade.CurrentLandmarks(*frame.basis, frame.camera, previous.flat(), workspace), sample.landmarks_px);
  }

  nlohmann::json report = {
      {"tracker", args.tracker},
      {"data", args.data},
      {"images", count},
      {"starts", args.starts},
      {"merge_starts_after", args.merge_starts_after},
      {"stages", cascade.num_stages()},
      {"simd", std::string(SimdLevelName(HostSimdLevel()))},
      {"leaf_precision", std::string(LeafPrecisionName(cascade.stages()[0].regressor.leaf_precision()))}};
  // The frame as the tracker runs it: all starts through the cascade, or through the first stages and
  // then their mean through the rest (--merge-starts-after; the plain mean, as at L = 20 here).
  const int merged_stage = MergedStage(args.merge_starts_after, cascade.num_stages());
  fmt::print("bench predict: {} images of {}, L = {} starts, T = {} stages{}, {} kernels, {} leaves\n", count,
             args.data, args.starts, cascade.num_stages(),
             merged_stage > 0 ? fmt::format(" (starts merged after stage {})", merged_stage) : "",
             SimdLevelName(HostSimdLevel()), LeafPrecisionName(cascade.stages()[0].regressor.leaf_precision()));

  // The same frames one start at a time (CascadeRegressor::Predict per start, then the mean): the path
  // without the batched stage-by-stage kernels, as a baseline measured in this run.
  {
    CascadeRegressor::Workspace workspace;
    std::vector<double> cpu_ms;
    double max_difference = 0;
    for (int i = 0; i < count; ++i) {
      const Frame& frame = frames[i];
      cascade.CurrentLandmarks(*frame.basis, frame.camera, frame.starts[0].flat(), workspace);  // converts the basis
      const double cpu_start = ThreadCpuSeconds();
      Eigen::VectorXd sum = Eigen::VectorXd::Zero(cascade.layout().size());
      for (const MotionVector& start : frame.starts)
        sum += cascade.Predict(images.grey[i], *frame.basis, frame.camera, start, nullptr, &workspace).flat();
      cpu_ms.push_back(1e3 * (ThreadCpuSeconds() - cpu_start));
      const MotionVector batched =
          cascade.PredictMany(images.grey[i], *frame.basis, frame.camera, frame.starts, nullptr, &workspace);
      max_difference = std::max(max_difference, (sum / frame.starts.size() - batched.flat()).cwiseAbs().maxCoeff());
    }
    fmt::print(
        "  one start at a time (Predict × L): thread CPU per frame median {:.3f} ms; largest difference from "
        "the batched result {:.3g}\n",
        Percentile(cpu_ms, 0.5), max_difference);
    report["one_start_at_a_time"] = {{"thread_cpu_ms_median", Percentile(cpu_ms, 0.5)},
                                     {"max_difference", max_difference}};
  }

  const auto predict = [&](const cv::Mat& grey, const Frame& frame, CascadeRegressor::Workspace& workspace,
                           int threads) {
    const MotionVector mean = cascade.PredictMany(grey, *frame.basis, frame.camera, frame.starts, nullptr, &workspace,
                                                  nullptr, threads, nullptr, merged_stage);
    if (merged_stage < 0) return mean;
    return cascade.Predict(grey, *frame.basis, frame.camera, mean, nullptr, &workspace, -1, merged_stage);
  };
  std::vector<double> end_errors(count), end_errors_68(count);
  double cascade_one_thread_cpu_ms = -1;  // the cascade's side of the dlib ratio
  for (int threads : thread_counts) {
    CascadeRegressor::Workspace workspace;
    std::vector<double> wall_ms, cpu_ms;
    Progress progress(fmt::format("predict ({} thread{})", threads, threads > 1 ? "s" : ""),
                      static_cast<size_t>(args.rounds) * count);
    // Frame by frame, as a tracker sees a face: the first call per image (new identity: the basis is
    // converted for the kernels) is not timed, the next `rounds` calls are.
    for (int i = 0; i < count; ++i) {
      const Frame& frame = frames[i];
      const MotionVector mean = predict(images.grey[i], frame, workspace, threads);
      const Landmarks2D landmarks = cascade.CurrentLandmarks(*frame.basis, frame.camera, mean.flat(), workspace);
      end_errors[i] = NormalizedLandmarkError(landmarks, set.samples[i].landmarks_px);
      end_errors_68[i] = NormalizedLandmarkError(landmarks, set.samples[i].landmarks_px, LandmarkSubset::k68);
      for (int round = 0; round < args.rounds; ++round) {
        const Stopwatch wall_clock;
        const double cpu_start = ThreadCpuSeconds();
        predict(images.grey[i], frame, workspace, threads);
        cpu_ms.push_back(1e3 * (ThreadCpuSeconds() - cpu_start));
        wall_ms.push_back(1e3 * wall_clock.WallSeconds());
        progress.Advance();
      }
    }
    progress.Finish();
    fmt::print("  {} thread{}: wall per frame median {:.3f} ms, p90 {:.3f} ms, mean {:.3f} ms", threads,
               threads > 1 ? "s" : " ", Percentile(wall_ms, 0.5), Percentile(wall_ms, 0.9), Mean(wall_ms));
    if (threads == 1) {
      cascade_one_thread_cpu_ms = Percentile(cpu_ms, 0.5);
      fmt::print("; thread CPU median {:.3f} ms", cascade_one_thread_cpu_ms);
    }
    fmt::print("\n");
    report["timing"].push_back({{"threads", threads},
                                {"wall_ms_median", Percentile(wall_ms, 0.5)},
                                {"wall_ms_p90", Percentile(wall_ms, 0.9)},
                                {"wall_ms_mean", Mean(wall_ms)},
                                {"thread_cpu_ms_median", threads == 1 ? Percentile(cpu_ms, 0.5) : 0.0}});
  }
  if (args.dlib_baseline) {
    // dlib aligns each face from the box the tracker's initialization would give it (the Haar
    // convention made from the label, then DlibBoxFromHaarBox), in the same grey image, one thread: once
    // as dlib's own object (the baseline) and once as gombf runs it, on the cached arrays in place.
    struct Alignment {
      double thread_cpu_ms_median;
      std::vector<double> errors;
    };
    auto align_all = [&](const LandmarkDetector& dlib) {
      std::vector<double> cpu_ms, errors(count);
      for (int i = 0; i < count; ++i) {
        const cv::Rect2d box = DlibBoxFromLandmarks(set.samples[i].landmarks_px);
        errors[i] = NormalizedLandmarkError(dlib.Detect(images.grey[i], box), set.samples[i].landmarks_px);
        for (int round = 0; round < args.rounds; ++round) {
          const double cpu_start = ThreadCpuSeconds();
          dlib.Detect(images.grey[i], box);
          cpu_ms.push_back(1e3 * (ThreadCpuSeconds() - cpu_start));
        }
      }
      return Alignment{Percentile(cpu_ms, 0.5), std::move(errors)};
    };
    const Alignment dlib =
        align_all(LandmarkDetector(args.dlib_predictor, LandmarkDetector::Implementation::kDlibObject));
    const Alignment in_place = align_all(LandmarkDetector(args.dlib_predictor));
    fmt::print(
        "  dlib's shape predictor on the same images (one thread, from the initialisation's box): thread CPU "
        "median {:.3f} ms (gombf's in-place run of it {:.3f} ms, {:.2f}x), error mean {:.4f}, median {:.4f}{}",
        dlib.thread_cpu_ms_median, in_place.thread_cpu_ms_median,
        dlib.thread_cpu_ms_median / in_place.thread_cpu_ms_median, Mean(dlib.errors), Percentile(dlib.errors, 0.5),
        in_place.errors == dlib.errors ? "" : " (the in-place run's errors DIFFER)");
    report["dlib"] = {{"predictor", args.dlib_predictor},
                      {"thread_cpu_ms_median", dlib.thread_cpu_ms_median},
                      {"in_place_thread_cpu_ms_median", in_place.thread_cpu_ms_median},
                      {"in_place_errors_identical", in_place.errors == dlib.errors},
                      {"error_mean", Mean(dlib.errors)},
                      {"error_median", Percentile(dlib.errors, 0.5)}};
    if (cascade_one_thread_cpu_ms > 0) {
      fmt::print("; cascade / dlib (thread CPU, one thread) = {:.2f}",
                 cascade_one_thread_cpu_ms / dlib.thread_cpu_ms_median);
      report["dlib"]["cascade_over_dlib"] = cascade_one_thread_cpu_ms / dlib.thread_cpu_ms_median;
    }
    fmt::print("\n");
  }
  fmt::print(
      "  landmark error (66 points / outer-eye distance): starts mean {:.4f}; after the cascade mean {:.4f}, "
      "median {:.4f} (68 points: mean {:.4f})\n",
      Mean(start_errors), Mean(end_errors), Percentile(end_errors, 0.5), Mean(end_errors_68));
  report["error"] = {{"start_mean", Mean(start_errors)},
                     {"mean", Mean(end_errors)},
                     {"median", Percentile(end_errors, 0.5)},
                     {"mean_68", Mean(end_errors_68)}};
  if (!args.json.empty()) {
    WriteTextFileAtomically(args.json, report.dump(2) + "\n");
    fmt::print("  wrote {}\n", args.json);
  }
}

const CommandRegistration registration(91, [](CLI::App& app) {
  CLI::App* group = GroupCommand(app, "bench", "Benchmarks at the paper's scale");
  auto args = std::make_shared<PredictBenchArgs>();
  CLI::App* predict = group->add_subcommand(
      "predict",
      "Per-frame cascade time (L starts, T stages) and landmark error of a trained tracker on labelled images");
  predict->add_option("--model", args->model, "Face model (.gfm) the tracker was trained with")->required();
  predict->add_option("--tracker", args->tracker, "Trained tracker (.gmbf)")->required();
  predict->add_option("--data", args->data, "Labelled images (.gds, e.g. from gombf label)")->required();
  predict->add_option("--starts", args->starts, "L: starts per frame (the tracker's default is 20)")
      ->check(IntegerIn(1, 1000));
  predict
      ->add_option("--merge-starts-after", args->merge_starts_after,
                   "Run the starts through this many stages, then their mean through the rest (0: all stages, "
                   "the paper)")
      ->capture_default_str()
      ->check(IntegerIn(0, 1000));
  predict->add_option("--threads", args->threads, "Comma-separated thread counts to time, e.g. 1,2")
      ->check(IntegerListIn(1, kMaxThreads));
  predict->add_option("--images", args->max_images, "Use the first N images only (0: all)")
      ->check(IntegerIn(0, 10000000));
  predict->add_option("--rounds", args->rounds, "Timing passes over the images")->check(IntegerIn(1, 100000));
  predict
      ->add_option("--rotation-sigma", args->rotation_sigma_deg,
                   "σ (degrees) of the previous frame's rotation around the label")
      ->check(NumberIn(0, 90));
  predict
      ->add_option("--translation-sigma", args->translation_sigma_cm,
                   "σ (cm) of the previous frame's translation around the label")
      ->check(NumberIn(0, 100));
  predict->add_option("--seed", args->seed, "Seed of the start perturbations")->check(Seed());
  predict->add_option("--json", args->json, "Also write the figures as JSON");
  predict->add_option("--dlib-predictor", args->dlib_predictor,
                      "dlib shape predictor timed on the same faces as the baseline");
  predict->add_flag("!--no-dlib", args->dlib_baseline, "Do not time dlib's shape predictor");
  predict->callback([args] { RunPredictBench(*args); });
});

}  // namespace

}  // namespace gombf::cli
