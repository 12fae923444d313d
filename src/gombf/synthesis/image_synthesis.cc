#include "gombf/synthesis/image_synthesis.h"

#include <omp.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <optional>

#include "gombf/core/enum_names.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/core/random.h"
#include "gombf/core/stopwatch.h"
#include "gombf/core/thread_count.h"
#include "gombf/io/image_io.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/render/face_renderer.h"
#include "gombf/render/overlay.h"
#include "gombf/render/scene_spec.h"
#include "gombf/synthesis/face_transfer.h"
#include "gombf/synthesis/scene_prior.h"
#include "gombf/synthesis/skin_albedo.h"

namespace gombf {

namespace {

constexpr int kSlotsPerHead = 30, kLightsPerHead = 4, kImagesPerHead = kSlotsPerHead * kLightsPerHead;
// Random streams (SeedForItem's `stream`), one per kind of choice.
enum Stream : uint64_t {
  kIdentity = 11,
  kAppearance,
  kLightChoice,
  kPoseSlot,
  kBackground,
  kTransferItem,
  kPhongTable
};

Eigen::VectorXf SampleIdentity(Rng& rng, const FaceModel& model) {
  Eigen::VectorXf identity(model.num_identities());
  for (int k = 0; k < model.num_identities(); ++k) identity[k] = float(StandardNormal(rng)) * model.identity_stddev[k];
  return identity;
}

// The labelled poses and expressions to draw from (--poses).
struct PoseSet {
  std::vector<EulerAngles> rotations;
  std::vector<Eigen::VectorXf> expressions;
  bool empty() const { return rotations.empty(); }
};

PoseSet LoadPoseSet(const std::filesystem::path& file, const FaceModel& model) {
  PoseSet set;
  if (file.empty()) return set;
  const TrainingSet training = ReadTrainingSet(file);
  GOMBF_CHECK(training.expression_names == model.expression_names,
              "--poses {}: its expression names differ from the model's", file.string());
  for (const TrainingSample& sample : training.samples) {
    GOMBF_CHECK(sample.expression.size() == model.num_expressions(),
                "--poses {}: a sample has {} expression weights, the model {}", file.string(), sample.expression.size(),
                model.num_expressions());
    set.rotations.push_back(sample.rotation);
    set.expressions.push_back(sample.expression.cast<float>().cwiseMax(0.0f).cwiseMin(1.0f));
  }
  GOMBF_CHECK(!set.empty(), "--poses {}: no samples", file.string());
  return set;
}

// Pose and expression for one slot of a head.
void SampleSlot(Rng& rng, const FaceModel& model, const PoseSet& poses, int slot, EulerAngles& rotation,
                Eigen::VectorXf& expression) {
  const int labelled = poses.empty() ? -1 : UniformInt(rng, 0, static_cast<int>(poses.rotations.size()) - 1);
  const EulerAngles sampled_pose = labelled >= 0 ? poses.rotations[labelled] : SamplePose(rng);
  const Eigen::VectorXf sampled_expression =
      labelled >= 0 ? poses.expressions[labelled] : SampleExpression(rng, model, /*neutral_probability=*/0.1);
  if (slot < 10) {
    rotation = sampled_pose;
    expression = Eigen::VectorXf::Zero(model.num_expressions());
  } else if (slot < 20) {
    rotation = {Radians(UniformDouble(rng, -5, 5)), Radians(UniformDouble(rng, -5, 5)),
                Radians(UniformDouble(rng, -5, 5))};
    expression = sampled_expression;
  } else {
    rotation = sampled_pose;
    expression = sampled_expression;
  }
}

// One thread's state: a renderer and the albedo of the head it last drew.
struct Worker {
  explicit Worker(const FaceModel& model, const RenderOptions& options) : renderer(model, options) {}
  FaceRenderer renderer;
  int head = -1;
  Eigen::VectorXf identity;
  Eigen::Matrix3Xf albedo;
};

struct TransferSource {
  TrainingSample sample;
};

FaceState StateOf(const TrainingSample& sample) {
  FaceState state;
  state.identity = sample.identity.cast<float>();
  state.expression = sample.expression.cast<float>().cwiseMax(0.0f).cwiseMin(1.0f);
  state.rotation = sample.rotation;
  state.translation_cm = sample.translation_cm;
  return state;
}

// A small change of pose and expression for the transfer style.
FaceState PerturbState(Rng& rng, const FaceModel& model, const FaceState& source) {
  FaceState target = source;
  target.rotation.yaw += Radians(UniformDouble(rng, -15, 15));
  target.rotation.pitch += Radians(UniformDouble(rng, -8, 8));
  target.rotation.roll += Radians(UniformDouble(rng, -6, 6));
  const double distance_scale = UniformDouble(rng, 0.95, 1.05);
  target.translation_cm.z() *= distance_scale;
  target.translation_cm.x() += UniformDouble(rng, -0.5, 0.5);
  target.translation_cm.y() += UniformDouble(rng, -0.5, 0.5);
  if (UniformDouble(rng) < 0.75) {
    const Eigen::VectorXf fresh = SampleExpression(rng, model, 0.2);
    const float keep = float(UniformDouble(rng, 0.0, 0.5));
    target.expression = (keep * source.expression + (1 - keep) * fresh).cwiseMin(1.0f);
  }
  return target;
}

}  // namespace

namespace {
constexpr std::array<EnumName<SynthStyle>, 3> kSynthStyleNames{
    {{SynthStyle::kPhong, "phong"}, {SynthStyle::kIbl, "ibl"}, {SynthStyle::kTransfer, "transfer"}}};
}  // namespace

SynthStyle ParseSynthStyle(const std::string& name) { return ValueNamed(kSynthStyleNames, name, "synthesis style"); }
std::string_view SynthStyleName(SynthStyle style) { return NameOf(kSynthStyleNames, style); }

void ImageSynthesisOptions::Validate() const {
  GOMBF_CHECK(count > 0, "--count {} must be positive", count);
  GOMBF_CHECK(size >= 32 && size <= 4096, "--size {} must lie in [32, 4096]", size);
  GOMBF_CHECK(!out_dir.empty(), "--out is required");
  GOMBF_CHECK(threads >= 0, "--threads {} must be >= 0", threads);
  GOMBF_CHECK(supersampling >= 1 && supersampling <= 4, "supersampling {} must be 1..4", supersampling);
  GOMBF_CHECK(image_extension == ".jpg" || image_extension == ".png", "image extension '{}' must be .jpg or .png",
              image_extension);
  GOMBF_CHECK(style != SynthStyle::kTransfer || !source.empty(),
              "--style transfer needs --source (a labelled .gds with images)");
  GOMBF_CHECK(style == SynthStyle::kIbl || (backgrounds.empty() && environments.empty()),
              "--backgrounds and --env apply to --style ibl only");
}

OutputFolderLayout SynthImagesOutputLayout() {
  return {{"images/", "train.gds", "train.interrupted.gds", "contact-sheet.png", "*.partial.*"}};
}

ImageSynthesisReport SynthesizeImages(const FaceModel& model, const ImageSynthesisOptions& options) {
  options.Validate();
  const Stopwatch clock;
  const LandmarkBasis basis(model);
  const PoseSet poses = LoadPoseSet(options.poses, model);
  const std::vector<std::filesystem::path> backgrounds = options.backgrounds.empty()
                                                             ? std::vector<std::filesystem::path>{}
                                                             : ListImages(options.backgrounds, "--backgrounds");
  const std::vector<std::filesystem::path> environments =
      options.environments.empty() ? std::vector<std::filesystem::path>{} : ListImages(options.environments, "--env");
  std::vector<TrainingSample> sources;
  if (options.style == SynthStyle::kTransfer) {
    const TrainingSet set = ReadTrainingSet(options.source);
    GOMBF_CHECK(set.model_fingerprint == model.Fingerprint(),
                "--source {}: made with another face model (fingerprint {:016x}, this model {:016x})",
                options.source.string(), set.model_fingerprint, model.Fingerprint());
    for (const TrainingSample& sample : set.samples)
      if (!sample.image.empty() && sample.identity.size() <= model.num_identities() &&
          sample.expression.size() == model.num_expressions())
        sources.push_back(sample);
    GOMBF_CHECK(!sources.empty(), "--source {}: no samples with an image and model coefficients",
                options.source.string());
  }
  std::optional<FaceTransfer> transfer;
  if (options.style == SynthStyle::kTransfer) transfer.emplace(model, basis);
  const std::vector<PhongLight> phong_table = PhongLightTable(SeedForItem(options.seed, kPhongTable));

  const std::filesystem::path image_dir = options.out_dir / "images";
  ClearOwnedOutputs(options.out_dir, SynthImagesOutputLayout());  // no image of an earlier, larger set stays
  std::filesystem::create_directories(image_dir);
  const int threads = ResolveThreadCount(options.threads);
  RenderOptions render_options;
  render_options.threads = 1;  // parallel over images instead
  render_options.supersampling = options.supersampling;
  std::vector<std::unique_ptr<Worker>> workers;
  for (int k = 0; k < threads; ++k) workers.push_back(std::make_unique<Worker>(model, render_options));

  std::vector<TrainingSample> samples(options.count);
  std::vector<uint8_t> done(options.count, 0);
  const std::string source_tag = "synth-" + std::string(SynthStyleName(options.style));
  std::optional<Progress> progress;
  if (options.show_progress) progress.emplace(source_tag, options.count);
  std::string first_error;
#pragma omp parallel for schedule(dynamic, 4) num_threads(threads)
  for (int i = 0; i < options.count; ++i) {
    if (InterruptRequested() || !first_error.empty()) continue;
    try {
      Worker& worker = *workers[omp_get_thread_num()];
      TrainingSample& sample = samples[i];
      FaceState state;
      PinholeCamera camera = PinholeCamera::Default(options.size, options.size);
      cv::Mat image;
      if (options.style == SynthStyle::kTransfer) {
        const TrainingSample& source = sources[i % sources.size()];
        const cv::Mat photo = ReadImage(source.image);
        camera = source.camera;
        GOMBF_CHECK(photo.cols == camera.width && photo.rows == camera.height,
                    "--source: {} is {}x{}, its label says {}x{}", source.image.string(), photo.cols, photo.rows,
                    camera.width, camera.height);
        Rng rng(SeedForItem(options.seed, kTransferItem, i));
        const FaceState from = StateOf(source);
        state = PerturbState(rng, model, from);
        image = transfer->Transfer(worker.renderer, photo, from, state, camera);
      } else {
        const int head = i / kImagesPerHead, slot = (i % kImagesPerHead) / kLightsPerHead, light = i % kLightsPerHead;
        if (worker.head != head) {
          Rng identity_rng(SeedForItem(options.seed, kIdentity, head));
          worker.identity = SampleIdentity(identity_rng, model);
          Rng appearance_rng(SeedForItem(options.seed, kAppearance, head));
          worker.albedo = ProceduralFaceAlbedo(model, SkinAppearance::Sample(appearance_rng));
          worker.head = head;
        }
        state.identity = worker.identity;
        Rng slot_rng(SeedForItem(options.seed, kPoseSlot, uint64_t(head) * kSlotsPerHead + slot));
        SampleSlot(slot_rng, model, poses, slot, state.rotation, state.expression);
        state.translation_cm = SampleTranslation(slot_rng, model, CameraFromModelRotation(state.rotation), camera);
        Lighting lighting;
        Rng background_rng(SeedForItem(options.seed, kBackground, i));
        if (options.style == SynthStyle::kPhong) {
          // Four distinct settings of the 72 per head.
          Rng choice(SeedForItem(options.seed, kLightChoice, head));
          std::vector<int> order(phong_table.size());
          for (size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
          for (int k = 0; k < kLightsPerHead; ++k)
            std::swap(order[k], order[UniformInt(choice, k, int(order.size()) - 1)]);
          lighting = Lighting::Phong(phong_table[order[light]]);
          image = NoiseBackground(background_rng, camera.width, camera.height);
        } else {
          Rng light_rng(SeedForItem(options.seed, kLightChoice, uint64_t(head) * kLightsPerHead + light));
          if (!environments.empty()) {
            const auto& file = environments[UniformInt(light_rng, 0, int(environments.size()) - 1)];
            lighting = Lighting::Sh(ShFromEnvironment(light_rng, ReadImage(file), file.string()));
          } else {
            lighting = Lighting::Sh(SampleShLighting(light_rng));
          }
          if (!backgrounds.empty()) {
            const auto& file = backgrounds[UniformInt(background_rng, 0, int(backgrounds.size()) - 1)];
            image = RandomCrop(background_rng, ReadImage(file), camera.width, camera.height);
          } else {
            image = ProceduralBackground(background_rng, camera.width, camera.height);
          }
        }
        FaceRenderRequest request = RenderRequestFor(state);
        request.albedo = &worker.albedo;
        RenderTarget target;
        target.color = image;
        worker.renderer.Render(request, lighting, camera, target);
        image = target.color;
      }
      sample.image = image_dir / fmt::format("{:06d}{}", i, options.image_extension);
      WriteImage(sample.image, image, options.jpeg_quality);
      sample.camera = camera;
      sample.identity = Eigen::VectorXd::Zero(model.num_identities());
      sample.identity.head(state.identity.size()) = state.identity.cast<double>();
      sample.expression = state.expression.cast<double>();
      sample.rotation = state.rotation;
      sample.translation_cm = state.translation_cm;
      sample.displacement_px.setZero();
      sample.landmarks_px =
          ExactLandmarks(basis, sample.identity, sample.expression, state.rotation, state.translation_cm, camera);
      sample.fit_residual = 0;
      sample.source = source_tag;
      sample.pixel_origin = 0;  // the renderer's 0-based pixel centres
      done[i] = 1;
      if (progress) progress->Advance();
    } catch (const std::exception& e) {
#pragma omp critical(synth_error)
      if (first_error.empty()) first_error = fmt::format("image {}: {}", i, e.what());
    }
  }
  if (progress) progress->Finish();
  GOMBF_CHECK(first_error.empty(), "synth {}: {}", SynthStyleName(options.style), first_error);
  TrainingSet set;
  set.model_fingerprint = model.Fingerprint();
  set.expression_names = model.expression_names;
  for (int i = 0; i < options.count; ++i)
    if (done[i]) set.samples.push_back(std::move(samples[i]));
  ImageSynthesisReport report;
  report.training_set = options.out_dir / "train.gds";
  // Interrupted: the images so far are kept, but never under the name of a finished set.
  if (InterruptRequested()) report.training_set = InterruptedOutputPath(report.training_set);
  WriteTrainingSet(report.training_set, set);
  report.images = static_cast<int>(set.samples.size());
  // A contact sheet of up to 24 images spread over the set, with their landmark labels drawn: a quick
  // visual check that the labels sit on the faces.
  if (!set.samples.empty()) {
    std::vector<cv::Mat> shown;
    std::vector<std::string> captions;
    const size_t n = set.samples.size(), count = std::min<size_t>(24, n);
    for (size_t k = 0; k < count; ++k) {
      const TrainingSample& sample = set.samples[k * n / count];
      cv::Mat image = ReadImage(sample.image);
      LandmarkStyle style;
      style.radius_px = std::max(1.0, image.cols / 300.0);
      DrawLandmarks(image, sample.landmarks_px, style);
      shown.push_back(image);
      captions.push_back(fmt::format("{} y{:.0f} p{:.0f} r{:.0f}", sample.image.stem().string(),
                                     Degrees(sample.rotation.yaw), Degrees(sample.rotation.pitch),
                                     Degrees(sample.rotation.roll)));
    }
    report.contact_sheet = options.out_dir / "contact-sheet.png";
    WriteImage(report.contact_sheet, ContactSheet(shown, captions, 6, 225, 225));
  }
  report.seconds = clock.WallSeconds();
  report.images_per_second = report.images / std::max(report.seconds, 1e-9);
  return report;
}

}  // namespace gombf
