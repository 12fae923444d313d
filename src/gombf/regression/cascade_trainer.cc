#include "gombf/regression/cascade_trainer.h"

#include <omp.h>
#include <spdlog/spdlog.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/landmarks.h"
#include "gombf/core/progress.h"
#include "gombf/core/random.h"
#include "gombf/core/stopwatch.h"
#include "gombf/core/thread_count.h"
#include "gombf/io/image_io.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/regression/training_pairs.h"
#include "gombf/regression/training_views.h"

namespace gombf {

namespace {

// Random streams of one training run (SeedForItem(seed, stream, item)).
constexpr uint64_t kStreamTrainingStarts = 0x7101;
constexpr uint64_t kStreamValidationStarts = 0x7102;
constexpr uint64_t kStreamStageFeatures = 0x7103;
constexpr uint64_t kStreamStageRegressor = 0x7104;

// The pairs of one labelled set and the per-image data prediction needs.
struct PairSet {
  const LabelledImages* images = nullptr;
  std::vector<PersonalizedLandmarkBasis> bases;
  std::vector<PinholeCamera> cameras;
  Eigen::MatrixXd truth;  // P × images
  TrainingStarts starts;  // motion: the current P of every pair
};

PairSet MakePairSet(const LabelledImages& images, const LandmarkBasis& basis, const Eigen::MatrixXd& pool,
                    bool pool_is_set, const CascadeOptions& options, uint64_t stream, const char* what) {
  const TrainingSet& set = *images.set;
  PairSet pairs;
  pairs.images = &images;
  const int m = basis.num_expressions();
  pairs.truth.resize(MotionLayout{m}.size(), set.samples.size());
  for (size_t i = 0; i < set.samples.size(); ++i) {
    const TrainingSample& sample = set.samples[i];
    GOMBF_CHECK(sample.expression.size() == m, "{} sample {} ({}): {} expression weights, the model has {}", what, i,
                sample.image.string(), sample.expression.size(), m);
    GOMBF_CHECK(sample.identity.size() <= basis.num_identities(),
                "{} sample {} ({}): {} identity coefficients, the model has {}", what, i, sample.image.string(),
                sample.identity.size(), basis.num_identities());
    pairs.bases.emplace_back(basis, sample.identity);
    pairs.cameras.push_back(sample.camera);
    pairs.truth.col(i) = TruthMotion(sample).flat();
  }
  pairs.starts = MakeTrainingStarts(set, pool, pool_is_set, options, stream);
  return pairs;
}

// Runs visit(k, image, current, workspace) for every pair k in parallel, with `current` holding the
// pair's motion vector and one cascade workspace per thread.
template <typename Visit>
void ForEachPair(const PairSet& pairs, int threads, Visit visit) {
  const int n = pairs.starts.size();
#pragma omp parallel num_threads(threads)
  {
    CascadeRegressor::Workspace workspace;
    Eigen::VectorXd current;
#pragma omp for schedule(dynamic, 256)
    for (int k = 0; k < n; ++k) {
      current = pairs.starts.motion.col(k);
      visit(k, pairs.starts.image[k], current, workspace);
    }
  }
}

// The normalised landmark error of one pair at `current` (a huge value for a degenerate state, so a mean
// stays finite and ranks it last).
double PairLandmarkError(const CascadeRegressor& cascade, const PairSet& pairs, int image,
                         const Eigen::VectorXd& current, CascadeRegressor::Workspace& workspace) {
  const Landmarks2D landmarks = cascade.CurrentLandmarks(pairs.bases[image], pairs.cameras[image], current, workspace);
  const double error = NormalizedLandmarkError(landmarks, pairs.images->set->samples[image].landmarks_px);
  return std::isfinite(error) ? error : 1e9;
}

// Summed in pair order: the same for any thread count.
double Mean(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return sum / std::max<size_t>(values.size(), 1);
}

PairErrors MeasurePairs(const CascadeRegressor& cascade, const PairSet& pairs, int threads) {
  const int n = pairs.starts.size();
  const MotionLayout layout = cascade.layout();
  std::vector<double> errors(n);
  // Squared errors per pair and modality, summed serially afterwards: the result does not depend on
  // the thread count.
  Eigen::Matrix4Xd squared(4, n);
  ForEachPair(pairs, threads,
              [&](int k, int image, const Eigen::VectorXd& current, CascadeRegressor::Workspace& workspace) {
                errors[k] = PairLandmarkError(cascade, pairs, image, current, workspace);
                for (Modality modality : kAllModalities) {
                  const int offset = layout.offset(modality), length = layout.length(modality);
                  const double scale = modality == Modality::kRotation ? 1.0 / kRadiansPerDegree : 1.0;
                  squared(static_cast<int>(modality), k) =
                      ((pairs.truth.col(image).segment(offset, length) - current.segment(offset, length)) * scale)
                          .squaredNorm();
                }
              });
  PairErrors result;
  result.pairs = n;
  result.landmark_error_mean = Mean(errors);
  std::vector<double> sorted = errors;
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
  result.landmark_error_median = n > 0 ? sorted[n / 2] : 0;
  for (Modality modality : kAllModalities) {
    double total = 0;
    for (int k = 0; k < n; ++k) total += squared(static_cast<int>(modality), k);
    result.rmse[static_cast<int>(modality)] = std::sqrt(total / (std::max(n, 1) * layout.length(modality)));
  }
  return result;
}

// Applies one trained stage to every pair, exactly as CascadeRegressor::Predict does at run time.
void ApplyStageToPairs(const CascadeRegressor& cascade, int stage, PairSet& pairs, int threads) {
  ForEachPair(pairs, threads, [&](int k, int image, Eigen::VectorXd& current, CascadeRegressor::Workspace& workspace) {
    cascade.ApplyStage(stage, pairs.images->grey[image], pairs.bases[image], pairs.cameras[image], current, workspace);
    pairs.starts.motion.col(k) = current;
  });
}

// Adds a stage's prediction from a pair's pixels at this stage to its motion: CascadeRegressor::ApplyStage
// without the extraction, for pixels the trainer already has (the same floats added in the same order).
void AddStagePrediction(const CascadeRegressor& cascade, const StageRegressor& stage, const uint8_t* pixels,
                        const PinholeCamera& camera, Eigen::VectorXd& current, CascadeRegressor::Workspace& workspace) {
  workspace.delta.assign(current.size(), 0.f);
  stage.PredictAdd(pixels, workspace.delta.data());
  cascade.AddStageOutput(workspace.delta.data(), camera, current);
}

// Moves every pair on by the stage just trained, from the pixels its training extracted (equal to
// ApplyStageToPairs, which re-extracts them; --resume replays that way and must give the same bytes).
void AdvancePairs(const CascadeRegressor& cascade, const StageRegressor& stage, const FeatureMatrix& pixels,
                  PairSet& pairs, int threads) {
  ForEachPair(pairs, threads, [&](int k, int image, Eigen::VectorXd& current, CascadeRegressor::Workspace& workspace) {
    AddStagePrediction(cascade, stage, pixels.row(k), pairs.cameras[image], current, workspace);
    pairs.starts.motion.col(k) = current;
  });
}

// The pairs' mean landmark error after `stage` (not yet in the cascade), from their pixels at this
// stage: what AdvancePairs and MeasurePairs would give with it, leaving the pairs as they are.
double MeanLandmarkErrorAfterStage(const CascadeRegressor& cascade, const StageRegressor& stage,
                                   const FeatureMatrix& pixels, const PairSet& pairs, int threads) {
  std::vector<double> errors(pairs.starts.size());
  ForEachPair(pairs, threads, [&](int k, int image, Eigen::VectorXd& current, CascadeRegressor::Workspace& workspace) {
    AddStagePrediction(cascade, stage, pixels.row(k), pairs.cameras[image], current, workspace);
    errors[k] = PairLandmarkError(cascade, pairs, image, current, workspace);
  });
  return Mean(errors);
}

// The regression problem of one stage on a pair set: each pair's pixels at its current landmarks and
// its target P̂ − P (StageTarget). `progress` (may be null) advances by the pairs done.
void ExtractStageProblem(const CascadeRegressor& cascade, const ShapeIndexedFeatures& features, const PairSet& pairs,
                         int threads, Progress* progress, FeatureMatrix& pixels, Eigen::MatrixXf& targets) {
  const int n = pairs.starts.size();
  const int P = cascade.layout().size();
  pixels = FeatureMatrix(n, features.size());
  targets.resize(n, P);
  ForEachPair(pairs, threads,
              [&](int k, int image, const Eigen::VectorXd& current, CascadeRegressor::Workspace& workspace) {
                const Landmarks2D landmarks =
                    cascade.CurrentLandmarks(pairs.bases[image], pairs.cameras[image], current, workspace);
                features.Extract(pairs.images->grey[image], landmarks, pixels.row(k));
                float target[kMaxStageOutputs];
                cascade.StageTarget(pairs.truth.col(image), current, pairs.cameras[image], target);
                for (int p = 0; p < P; ++p) targets(k, p) = target[p];
                if (progress && (k & 255) == 0) progress->Advance(std::min(256, n - k));
              });
}

}  // namespace

LabelledImages LoadGreyImages(const TrainingSet& set, bool show_progress, const PhotometricViewOptions* photometric) {
  if (photometric) photometric->Validate();
  LabelledImages images;
  images.set = &set;
  images.grey.resize(set.samples.size());
  std::unique_ptr<Progress> progress;
  if (show_progress) progress = std::make_unique<Progress>("decoding images", set.samples.size());
  std::vector<std::string> failures(set.samples.size());
#pragma omp parallel for schedule(dynamic, 8)
  for (size_t i = 0; i < set.samples.size(); ++i) {
    const TrainingSample& sample = set.samples[i];
    cv::Mat grey;
    // An exception must not leave the OpenMP region: an unreadable or damaged image (ReadImage names a
    // truncated JPEG or PNG, which cv::imread decodes partly with only a warning) and a view the file cannot
    // give are recorded and reported after the loop.
    try {
      grey = ReadImage(sample.image, ImageColor::kGray);
      grey = SampleView(grey, sample);
      if (photometric && photometric->active()) grey = PhotometricView(grey, *photometric, i);
    } catch (const std::exception& e) {
      failures[i] = e.what();
    }
    if (!failures[i].empty()) {
      grey = cv::Mat();
    } else if (grey.empty()) {
      failures[i] = fmt::format("cannot read image {}", sample.image.string());
    } else if ((sample.camera.width > 0 && grey.cols != sample.camera.width) ||
               (sample.camera.height > 0 && grey.rows != sample.camera.height)) {
      failures[i] = fmt::format("image {} is {}x{}, its label says {}x{}", sample.image.string(), grey.cols, grey.rows,
                                sample.camera.width, sample.camera.height);
    }
    images.grey[i] = std::move(grey);
    if (progress) progress->Advance();
  }
  if (progress) progress->Finish();
  for (const auto& failure : failures) GOMBF_CHECK(failure.empty(), "training images: {}", failure);
  return images;
}

uint64_t TrainingDataFingerprint(const TrainingSet& set) {
  ByteWriter w;
  w.Put<uint64_t>(set.model_fingerprint);
  w.Put<uint64_t>(set.samples.size());
  for (const auto& sample : set.samples) {
    w.PutString(sample.image.filename().string());
    w.Put(sample.camera.focal_length_px);
    w.Put(sample.camera.cx);
    w.Put(sample.camera.cy);
    w.PutMatrix(sample.identity);
    w.PutMatrix(sample.expression);
    w.PutMatrix(sample.rotation.AsVector());  // as a 3×1 matrix, as when it was a vector
    w.PutMatrix(sample.translation_cm);
    w.PutMatrix(sample.displacement_px);
    w.PutMatrix(sample.landmarks_px);
    // Views other than the file itself (format 2 of .gds); absent for plain samples, so fingerprints of
    // older data stay what they were.
    if (sample.mirrored || sample.image_scale != 1) {
      w.Put<uint8_t>(sample.mirrored ? 1 : 0);
      w.Put(sample.image_scale);
      w.Put<int32_t>(sample.camera.width);
      w.Put<int32_t>(sample.camera.height);
    }
  }
  return Fingerprint64(w.bytes());
}

TrainedTracker TrainCascade(const FaceModel& model, const LabelledImages& training, const LabelledImages* validation,
                            const CascadeTrainerOptions& trainer_options, const TrainedTracker* resume) {
  const CascadeOptions& options = trainer_options.cascade;
  options.Validate();
  GOMBF_CHECK(training.set && training.grey.size() == training.set->samples.size(),
              "cascade training: the training images are not loaded");
  const TrainingSet& set = *training.set;
  GOMBF_CHECK(set.samples.size() >= 2, "cascade training: {} training images (at least 2 needed)", set.samples.size());
  const uint64_t model_fingerprint = model.Fingerprint();
  GOMBF_CHECK(set.model_fingerprint == model_fingerprint,
              "cascade training: the training set was labelled with face model {:016x}, the given model is {:016x}",
              set.model_fingerprint, model_fingerprint);
  if (validation) {
    GOMBF_CHECK(validation->set && validation->grey.size() == validation->set->samples.size(),
                "cascade training: the validation images are not loaded");
    GOMBF_CHECK(validation->set->model_fingerprint == model_fingerprint,
                "cascade training: the validation set was labelled with face model {:016x}, the given model is {:016x}",
                validation->set->model_fingerprint, model_fingerprint);
  }
  // α against the model's own σ (the .gds reader could only refuse absurd values).
  const auto check_identities = [&](const TrainingSet& labels, const char* kind) {
    for (size_t i = 0; i < labels.samples.size(); ++i)
      CheckIdentityWithinModel(
          labels.samples[i].identity, model,
          fmt::format("cascade training: {} sample {} ({})", kind, i,
                      labels.samples[i].image.empty() ? labels.samples[i].source : labels.samples[i].image.string()));
  };
  check_identities(set, "training");
  if (validation) check_identities(*validation->set, "validation");
  GOMBF_CHECK(options.stage.ridge_lambda_candidates.empty() || validation,
              "cascade training: choosing the ridge λ among {} candidates needs validation data (--validation)",
              options.stage.ridge_lambda_candidates.size());
  const int threads = ResolveThreadCount(options.threads);
  const int m = model.num_expressions();
  const MotionLayout layout{m};
  const LandmarkBasis basis(model);
  // One pixel convention for every pair (ReadTrainingSets brings mixed sets to one); the tracker's
  // landmarks are then in it.
  const double pixel_origin = set.samples.front().pixel_origin;
  for (size_t i = 0; i < set.samples.size(); ++i)
    GOMBF_CHECK(set.samples[i].pixel_origin == pixel_origin,
                "cascade training: sample {} ({}) has pixel origin {}, sample 0 has {} (use WithCommonPixelOrigin)", i,
                set.samples[i].image.string(), set.samples[i].pixel_origin, pixel_origin);
  if (validation)
    for (const auto& sample : validation->set->samples)
      GOMBF_CHECK(sample.pixel_origin == pixel_origin,
                  "cascade training: validation sample {} has pixel origin {}, the training set {}",
                  sample.image.string(), sample.pixel_origin, pixel_origin);

  TrainedTracker tracker;
  tracker.model_fingerprint = model_fingerprint;
  tracker.expression_names = model.expression_names;
  tracker.training_expressions = ExpressionPool(set);
  tracker.training.stages_planned = options.stages;
  tracker.training.training_data_fingerprint = TrainingDataFingerprint(set);
  tracker.training.training_images = static_cast<int>(set.samples.size());
  tracker.training.data_files = trainer_options.data_files;
  tracker.training.pixel_origin = pixel_origin;

  if (resume) {
    CheckTrackerMatchesModel(*resume, model, "the checkpoint");
    ByteWriter mine, theirs;
    options.Serialize(mine, kTrackerVersion);
    resume->cascade.options().Serialize(theirs, kTrackerVersion);
    GOMBF_CHECK(mine.bytes() == theirs.bytes(),
                "cascade training: --resume with options that differ from the checkpoint's (regressor, stages, "
                "ferns, depth, features, lambda and seed must be the same)");
    GOMBF_CHECK(resume->training.training_data_fingerprint == tracker.training.training_data_fingerprint,
                "cascade training: --resume with other training data than the checkpoint's ({:016x} vs {:016x})",
                tracker.training.training_data_fingerprint, resume->training.training_data_fingerprint);
    tracker.cascade = resume->cascade;
    tracker.training.stage_ridge_lambdas = resume->training.stage_ridge_lambdas;
  } else {
    std::vector<Landmarks2D> shapes;
    shapes.reserve(set.samples.size());
    for (const auto& sample : set.samples) shapes.push_back(sample.landmarks_px);
    tracker.cascade = CascadeRegressor(options, FeatureReference::FromShapes(shapes), m);
  }
  const int resumed_stages = tracker.cascade.num_stages();

  PairSet train_pairs =
      MakePairSet(training, basis, tracker.training_expressions, true, options, kStreamTrainingStarts, "training");
  std::optional<PairSet> validation_pairs;
  if (validation)
    validation_pairs = MakePairSet(*validation, basis, tracker.training_expressions, false, options,
                                   kStreamValidationStarts, "validation");
  const int n = train_pairs.starts.size();
  spdlog::info("cascade training: {} images, {} pairs, P = {}, {} stages of {} ({} threads){}", set.samples.size(), n,
               layout.size(), options.stages, RegressorKindName(options.stage.kind), threads,
               validation_pairs ? fmt::format(", {} validation pairs", validation_pairs->starts.size()) : "");

  auto report = [&](StageLog log) {
    log.training = MeasurePairs(tracker.cascade, train_pairs, threads);
    if (validation_pairs) log.validation = MeasurePairs(tracker.cascade, *validation_pairs, threads);
    if (trainer_options.on_stage) trainer_options.on_stage(log);
  };
  report(StageLog{});
  // Resuming: replay the stages the checkpoint holds; the pairs then are where training left them.
  for (int s = 0; s < resumed_stages; ++s) {
    ApplyStageToPairs(tracker.cascade, s, train_pairs, threads);
    if (validation_pairs) ApplyStageToPairs(tracker.cascade, s, *validation_pairs, threads);
    StageLog log;
    log.stage = s + 1;
    report(log);
  }

  StageOptions stage_options = options.stage;
  stage_options.threads = threads;
  for (int s = resumed_stages; s < options.stages; ++s) {
    if (trainer_options.should_stop && trainer_options.should_stop()) break;
    StageLog log;
    log.stage = s + 1;
    Stopwatch clock;
    CascadeRegressor::Stage stage;
    stage.features =
        ShapeIndexedFeatures::Sample(tracker.cascade.reference(), options.num_features, options.feature_radius,
                                     SeedForItem(options.seed, kStreamStageFeatures, s));
    FeatureMatrix pixels;
    Eigen::MatrixXf targets;
    {
      std::unique_ptr<Progress> progress;
      if (trainer_options.show_progress)
        progress = std::make_unique<Progress>(fmt::format("stage {}/{}: features", s + 1, options.stages), n);
      ExtractStageProblem(tracker.cascade, stage.features, train_pairs, threads, progress.get(), pixels, targets);
      if (progress) progress->Finish();
    }
    // The validation pairs' own problem: scored by the stage, and what chooses λ among candidates.
    FeatureMatrix validation_pixels;
    Eigen::MatrixXf validation_targets;
    if (validation_pairs)
      ExtractStageProblem(tracker.cascade, stage.features, *validation_pairs, threads, nullptr, validation_pixels,
                          validation_targets);
    StageValidation stage_validation{&validation_pixels, &validation_targets, {}};
    // λ candidates are judged by what the stage is for: the validation landmark error after it.
    if (validation_pairs)
      stage_validation.score = [&](const StageRegressor& candidate) {
        return MeanLandmarkErrorAfterStage(tracker.cascade, candidate, validation_pixels, *validation_pairs, threads);
      };
    log.seconds_features = clock.WallSeconds();
    clock.Restart();
    stage.regressor = StageRegressor::Train(pixels, targets, layout, stage_options,
                                            SeedForItem(options.seed, kStreamStageRegressor, s), &log.report,
                                            validation_pairs ? &stage_validation : nullptr);
    tracker.training.stage_ridge_lambdas.push_back(log.report.ridge_lambda);
    log.seconds_regressor = clock.WallSeconds();
    targets.resize(0, 0);
    tracker.cascade.AddStage(std::move(stage));
    clock.Restart();
    const StageRegressor& trained = tracker.cascade.stages().back().regressor;
    AdvancePairs(tracker.cascade, trained, pixels, train_pairs, threads);
    pixels = FeatureMatrix();
    if (validation_pairs) AdvancePairs(tracker.cascade, trained, validation_pixels, *validation_pairs, threads);
    log.seconds_apply = clock.WallSeconds();
    if (!trainer_options.checkpoint.empty()) WriteTrackerFile(trainer_options.checkpoint, tracker);
    report(log);
  }
  return tracker;
}

}  // namespace gombf
