#include "gombf/evaluation/pipeline_steps.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/enum_names.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/core/stopwatch.h"
#include "gombf/evaluation/video_evaluation.h"
#include "gombf/fitting/initializer.h"
#include "gombf/io/frame_source.h"
#include "gombf/io/training_set.h"
#include "gombf/io/video_folder.h"
#include "gombf/tracking/track_session.h"

namespace gombf {

namespace fs = std::filesystem;

namespace {

std::string ReadWholeFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

nlohmann::json ErrorsToJson(const PairErrors& errors) {
  return {{"pairs", errors.pairs},
          {"mean", errors.landmark_error_mean},
          {"median", errors.landmark_error_median},
          {"rmse", std::vector<double>(errors.rmse.begin(), errors.rmse.end())}};
}

PairErrors ErrorsFromJson(const nlohmann::json& json) {
  PairErrors errors;
  errors.pairs = json.at("pairs").get<int>();
  errors.landmark_error_mean = json.at("mean").get<double>();
  errors.landmark_error_median = json.at("median").get<double>();
  const auto rmse = json.at("rmse").get<std::vector<double>>();
  GOMBF_CHECK(rmse.size() == 4, "training log: rmse has {} values, expected 4", rmse.size());
  std::copy(rmse.begin(), rmse.end(), errors.rmse.begin());
  return errors;
}

fs::path LogPath(const fs::path& tracker_file) { return fs::path(tracker_file.string() + ".log.json"); }

void WriteTrainingLog(const fs::path& tracker_file, const std::vector<StageLog>& logs, double seconds, int images) {
  nlohmann::json stages = nlohmann::json::array();
  for (const StageLog& log : logs) {
    nlohmann::json entry = {{"stage", log.stage},
                            {"training", ErrorsToJson(log.training)},
                            {"seconds_features", log.seconds_features},
                            {"seconds_regressor", log.seconds_regressor},
                            {"seconds_apply", log.seconds_apply},
                            {"seconds_ferns", log.report.seconds_ferns},
                            {"seconds_global", log.report.seconds_global},
                            {"seconds_statistics", log.report.seconds_statistics}};
    if (log.validation) entry["validation"] = ErrorsToJson(*log.validation);
    stages.push_back(entry);
  }
  const nlohmann::json json = {{"seconds", seconds}, {"training_images", images}, {"stages", stages}};
  WriteTextFileAtomically(LogPath(tracker_file), json.dump(1));
}

}  // namespace

bool PreparePipelineFolder(const fs::path& out, std::string_view option, bool overwrite,
                           const OutputFolderLayout& layout, const std::vector<fs::path>& inputs) {
  std::error_code error;
  if (!overwrite && fs::is_directory(out / ".stages", error)) {
    for (const fs::path& input : inputs)
      GOMBF_CHECK(input.empty() || !SameFile(out, input), "{} {}: is the same folder as the input {}", option,
                  out.string(), input.string());
    return true;  // an earlier run of the pipeline: continued
  }
  PrepareOutputFolder(out, option, overwrite, layout, inputs);
  return false;
}

void ThrowIfInterrupted(const std::string& where) {
  if (InterruptRequested()) Fail("interrupted during {} (finished steps are kept; run again to continue)", where);
}

StepCache::StepCache(fs::path root, bool fresh) : root_(std::move(root)), fresh_(fresh) {
  fs::create_directories(root_ / ".stages");
}

fs::path StepCache::StampPath(const std::string& name) const {
  std::string file = name;
  for (char& c : file)
    if (c == '/' || c == ' ') c = '_';
  return root_ / ".stages" / (file + ".stamp");
}

bool StepCache::IsDone(const std::string& name, const std::string& parameters,
                       const std::vector<fs::path>& outputs) const {
  if (fresh_) return false;
  const fs::path stamp = StampPath(name);
  if (!fs::exists(stamp) || ReadWholeFile(stamp) != parameters) return false;
  return std::all_of(outputs.begin(), outputs.end(), [](const fs::path& p) { return fs::exists(p); });
}

bool StepCache::Run(const std::string& name, const std::string& parameters, const std::vector<fs::path>& outputs,
                    const std::function<void()>& work, const std::function<bool()>& valid) {
  if (IsDone(name, parameters, outputs)) {
    bool ok = true;
    if (valid) {
      try {
        ok = valid();
      } catch (const std::exception& e) {
        spdlog::warn("{}: cached output is not valid ({}); running the step again", name, e.what());
        ok = false;
      }
    }
    if (ok) {
      spdlog::info("  [{}] done earlier, kept ({})", name, outputs.empty() ? root_.string() : outputs[0].string());
      return false;
    }
  }
  fs::remove(StampPath(name));
  const Stopwatch clock;
  spdlog::info("  [{}] running", name);
  work();
  ThrowIfInterrupted(name);
  WriteTextFileAtomically(StampPath(name), parameters);
  spdlog::info("  [{}] finished in {:.1f} s", name, clock.WallSeconds());
  return true;
}

std::string DescribeTrainRequest(const TrainRequest& request) {
  ByteWriter writer;
  request.options.Serialize(writer, kTrackerVersion);
  uint32_t options_crc = Crc32(writer.bytes());
  std::string text = fmt::format("tracker {}\noptions crc {:08x}\nmax_images {}\nmax_validation {}\n", request.name,
                                 options_crc, request.max_images, request.max_validation_images);
  for (const auto& set : request.training_sets) text += "train " + set.string() + "\n";
  if (!request.validation_set.empty()) text += "validation " + request.validation_set.string() + "\n";
  return text;
}

namespace {

struct TrainingLogFile {
  std::vector<StageLog> logs;
  double seconds = 0;
  int training_images = 0;
};

TrainingLogFile ReadTrainingLog(const fs::path& log_file) {
  TrainingLogFile file;
  try {
    const nlohmann::json json = nlohmann::json::parse(ReadWholeFile(log_file));
    file.seconds = json.at("seconds").get<double>();
    file.training_images = json.at("training_images").get<int>();
    for (const auto& entry : json.at("stages")) {
      StageLog log;
      log.stage = entry.at("stage").get<int>();
      log.training = ErrorsFromJson(entry.at("training"));
      if (entry.contains("validation")) log.validation = ErrorsFromJson(entry.at("validation"));
      log.seconds_features = entry.at("seconds_features").get<double>();
      log.seconds_regressor = entry.at("seconds_regressor").get<double>();
      log.seconds_apply = entry.at("seconds_apply").get<double>();
      log.report.seconds_ferns = entry.at("seconds_ferns").get<double>();
      log.report.seconds_global = entry.at("seconds_global").get<double>();
      log.report.seconds_statistics = entry.at("seconds_statistics").get<double>();
      file.logs.push_back(log);
    }
  } catch (const nlohmann::json::exception& e) {
    Fail("{}: bad training log: {}", log_file.string(), e.what());
  }
  return file;
}

}  // namespace

TrainingRun ReadTrainingRun(const fs::path& tracker_file, const FaceModel& model, const std::string& name) {
  TrainingRun run;
  run.name = name;
  run.tracker = ReadTrackerFile(tracker_file, model);
  const fs::path log_file = LogPath(tracker_file);
  GOMBF_CHECK(fs::exists(log_file), "{}: the training log {} is missing", tracker_file.string(), log_file.string());
  TrainingLogFile file = ReadTrainingLog(log_file);
  run.logs = std::move(file.logs);
  run.seconds = file.seconds;
  run.training_images = file.training_images;
  GOMBF_CHECK(!run.logs.empty(), "{}: the training log has no stages", log_file.string());
  return run;
}

TrainingRun TrainTrackerStep(const FaceModel& model, const TrainRequest& request, StepCache& cache) {
  TrainingRun run;
  run.name = request.name;
  const std::string stage_name = "train " + request.name;
  const auto valid = [&] {
    const TrainedTracker tracker = ReadTrackerFile(request.out, model);
    return tracker.complete() && fs::exists(LogPath(request.out));
  };
  cache.Run(
      stage_name, DescribeTrainRequest(request), {request.out, LogPath(request.out)},
      [&] {
        TrainingSet training = ReadTrainingSets(request.training_sets);
        GOMBF_CHECK(training.model_fingerprint == model.Fingerprint(),
                    "{}: the training sets were labelled with face model {:016x}, not {:016x}", request.name,
                    training.model_fingerprint, model.Fingerprint());
        if (request.max_images > 0 && static_cast<int>(training.samples.size()) > request.max_images) {
          // Spread the subset over the whole set (sets are often sorted by source).
          std::vector<TrainingSample> subset;
          const size_t n = training.samples.size();
          for (int i = 0; i < request.max_images; ++i) subset.push_back(training.samples[i * n / request.max_images]);
          training.samples = std::move(subset);
        }
        std::optional<TrainingSet> validation;
        if (!request.validation_set.empty()) {
          validation = ReadTrainingSet(request.validation_set);
          const size_t n = validation->samples.size();
          if (request.max_validation_images > 0 && static_cast<int>(n) > request.max_validation_images) {
            std::vector<TrainingSample> subset;
            for (int i = 0; i < request.max_validation_images; ++i)
              subset.push_back(validation->samples[i * n / request.max_validation_images]);
            validation->samples = std::move(subset);
          }
        }
        const LabelledImages images = LoadGreyImages(training);
        std::optional<LabelledImages> validation_images;
        if (validation) validation_images = LoadGreyImages(*validation);

        // A checkpoint of this very request (the stamp is missing because it was interrupted): resume.
        std::optional<TrainedTracker> checkpoint;
        if (fs::exists(request.out)) {
          try {
            TrainedTracker previous = ReadTrackerFile(request.out, model);
            if (!previous.complete() &&
                previous.training.training_data_fingerprint == TrainingDataFingerprint(training) &&
                previous.training.stages_planned == request.options.stages) {
              spdlog::info("    resuming {} after stage {}", request.out.string(), previous.cascade.num_stages());
              checkpoint = std::move(previous);
            }
          } catch (const std::exception&) {
          }
        }
        std::vector<StageLog> logs;
        double seconds_before = 0;
        if (checkpoint && fs::exists(LogPath(request.out))) {
          // The log of the stages trained before the interrupt (written after every stage).
          try {
            TrainingLogFile previous = ReadTrainingLog(LogPath(request.out));
            for (const StageLog& log : previous.logs)
              if (log.stage <= checkpoint->cascade.num_stages()) logs.push_back(log);
            seconds_before = previous.seconds;
          } catch (const std::exception&) {
          }
        }
        const Stopwatch clock;
        const int images_used = static_cast<int>(training.samples.size());
        CascadeTrainerOptions trainer;
        trainer.cascade = request.options;
        trainer.checkpoint = request.out;
        for (const auto& set : request.training_sets) trainer.data_files.push_back(set.string());
        trainer.should_stop = [] { return InterruptRequested(); };
        trainer.on_stage = [&](const StageLog& log) {
          std::erase_if(logs, [&](const StageLog& old) { return old.stage == log.stage; });
          logs.push_back(log);
          std::sort(logs.begin(), logs.end(), [](const StageLog& a, const StageLog& b) { return a.stage < b.stage; });
          WriteTrainingLog(request.out, logs, seconds_before + clock.WallSeconds(), images_used);
          std::string line = fmt::format("    {} stage {:2d}/{}: train error {:.4f}", request.name, log.stage,
                                         request.options.stages, log.training.landmark_error_mean);
          if (log.validation) line += fmt::format(", validation {:.4f}", log.validation->landmark_error_mean);
          if (log.seconds_regressor > 0)
            line += fmt::format(" ({:.1f} s regressor, {:.1f} s features+apply)", log.seconds_regressor,
                                log.seconds_features + log.seconds_apply);
          spdlog::info("{}", line);
        };
        fs::create_directories(request.out.parent_path());
        const TrainedTracker tracker = TrainCascade(model, images, validation_images ? &*validation_images : nullptr,
                                                    trainer, checkpoint ? &*checkpoint : nullptr);
        ThrowIfInterrupted(stage_name);
        WriteTrainingLog(request.out, logs, seconds_before + clock.WallSeconds(), images_used);
      },
      valid);
  return ReadTrainingRun(request.out, model, request.name);
}

TrainedTracker TruncatedTracker(const TrainedTracker& tracker, int stages) {
  GOMBF_CHECK(stages >= 1 && stages <= tracker.cascade.num_stages(), "truncated tracker: {} stages of {}", stages,
              tracker.cascade.num_stages());
  TrainedTracker copy = tracker;
  CascadeOptions options = tracker.cascade.options();
  options.stages = stages;
  copy.cascade = CascadeRegressor(options, tracker.cascade.reference(), tracker.cascade.num_expressions());
  for (int s = 0; s < stages; ++s) copy.cascade.AddStage(tracker.cascade.stages()[s]);
  copy.training.stages_planned = stages;
  copy.training.stage_ridge_lambdas.resize(stages);
  return copy;
}

namespace {
constexpr std::array<EnumName<InitializerKind>, 3> kInitializerKindNames{
    {{InitializerKind::kDetector, "detector (Haar + dlib + fit)"},
     {InitializerKind::kAnnotation, "annotation (fit to the frame's ground-truth landmarks)"},
     {InitializerKind::kDetectorOrAnnotation, "detector, else the annotation"}}};
}  // namespace

std::string_view InitializerKindName(InitializerKind kind) { return NameOf(kInitializerKindNames, kind); }

TrackingResources::TrackingResources(const FaceModel& model_in, const LandmarkBasis& basis_in)
    : model(model_in), basis(basis_in), fitter(std::make_unique<LandmarkFitter>(model_in, basis_in)) {}

const LandmarkDetector& TrackingResources::Detector() {
  if (!detector) detector = std::make_unique<LandmarkDetector>();
  return *detector;
}

namespace {

// The annotated landmarks of the k-th frame (1-based, input order) of a video folder.
class AnnotationLookup {
 public:
  explicit AnnotationLookup(const fs::path& input) {
    if (!IsVideoFolder(input)) return;
    const VideoFolder video = OpenVideoFolder(input);
    const fs::path annotations = LandmarkFolder(video);
    if (annotations.empty()) return;
    landmarks_ = ReadFrameLandmarks(annotations);
    if (!video.images.empty()) {
      // OpenImageFolder reads images in name order: the k-th image's own number names its .pts.
      std::vector<fs::path> images;
      for (const auto& entry : fs::directory_iterator(video.images))
        if (entry.is_regular_file()) images.push_back(entry.path());
      std::sort(images.begin(), images.end());
      for (const auto& image : images)
        if (const auto number = FrameNumberFromFileName(image)) numbers_.push_back(*number);
    }
  }
  const Landmarks2D* Find(int64_t k) const {
    const int64_t number =
        numbers_.empty() ? k : (k >= 1 && k <= static_cast<int64_t>(numbers_.size()) ? numbers_[k - 1] : -1);
    const auto it = landmarks_.find(number);
    return it == landmarks_.end() ? nullptr : &it->second;
  }
  bool empty() const { return landmarks_.empty(); }

 private:
  std::map<int64_t, Landmarks2D> landmarks_;
  std::vector<int64_t> numbers_;
};

}  // namespace

TrackVideoResult TrackVideoStep(TrackingResources& resources, const TrainedTracker& trained,
                                const TrackVideoRequest& request) {
  TrackVideoResult result;
  auto annotations = std::make_shared<AnnotationLookup>(request.input);
  const bool wants_annotation = request.initializer != InitializerKind::kDetector;
  GOMBF_CHECK(!wants_annotation || !annotations->empty(),
              "track {}: the {} initializer needs annotated frames (annot/NNNNNN.pts)", request.input.string(),
              InitializerKindName(request.initializer));
  std::shared_ptr<FaceInitializer> detector;
  if (request.initializer != InitializerKind::kAnnotation)
    detector = std::make_shared<FaceInitializer>(*resources.fitter, resources.Detector());

  // The tracker counts frames before it calls the initializer, so its summary names the current frame.
  std::unique_ptr<FaceTracker> tracker;
  auto current = std::make_shared<FaceTracker*>(nullptr);
  const LandmarkFitter* fitter = resources.fitter.get();
  const InitializerKind kind = request.initializer;
  // Re-detections get the last tracked face as a hint (searched near first, fitting/face_search.h).
  HintedFrameInitializer initializer = [=, &result](const cv::Mat&, const cv::Mat& grey, const PinholeCamera& camera,
                                                    const Eigen::VectorXd* identity, int64_t,
                                                    const FaceSearchHint* hint) -> std::optional<Initialization> {
    if (detector) {
      if (std::optional<FaceInitialization> found = detector->TryInitialize(grey, &camera, identity, hint)) {
        ++result.detector_initializations;
        return Initialization{.fit = std::move(found->fit),
                              .detected_px = found->detection.landmarks_px,
                              .face_box = found->detection.haar_box};
      }
      if (kind == InitializerKind::kDetector) return std::nullopt;
    }
    const Landmarks2D* target = annotations->Find((*current)->summary().frames);
    if (!target) return std::nullopt;
    Initialization init;
    init.fit = identity ? fitter->FitWithIdentity(*target, camera, *identity) : fitter->Fit(*target, camera);
    init.detected_px = *target;
    const Eigen::Vector2d low = target->rowwise().minCoeff(), high = target->rowwise().maxCoeff();
    init.face_box = cv::Rect(cv::Point(static_cast<int>(low.x()), static_cast<int>(low.y())),
                             cv::Point(static_cast<int>(high.x()), static_cast<int>(high.y())));
    ++result.annotation_initializations;
    return init;
  };
  // No landmark observer, so no per-person calibration (TrackerOptions::calibration): these videos are
  // rendered from the face model, whose truth is the model's own landmark vertices, and pulling the track
  // toward dlib's 300-W landmark convention would move it away from that truth.
  tracker = std::make_unique<FaceTracker>(resources.model, resources.basis, trained, initializer, request.tracker,
                                          resources.fitter.get());
  *current = tracker.get();

  std::unique_ptr<FrameSource> source = IsVideoFolder(request.input)
                                            ? OpenVideoFolderFrames(OpenVideoFolder(request.input))
                                            : OpenFrameSource(request.input.string());
  TrackSessionOptions session;
  session.outputs.dir = request.out;
  session.overlay_video = request.overlay_video;
  session.max_frames = request.max_frames;
  session.quiet = request.quiet;
  session.input_description = source->Description();
  session.Validate();
  result.summary = RunTrackSession(*source, *tracker, resources.model, session);
  return result;
}

std::vector<double> LandmarkErrorsAgainstAnnotation(const fs::path& video, const fs::path& track_dir) {
  return EvaluatePredictions(video, track_dir, track_dir.filename().string()).Errors66();
}

}  // namespace gombf
