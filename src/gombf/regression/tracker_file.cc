#include "gombf/regression/tracker_file.h"

#include <cmath>
#include <functional>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"
#include "gombf/core/value_ranges.h"

namespace gombf {

std::vector<uint8_t> EncodeTrackerFile(const TrainedTracker& tracker) {
  const CascadeRegressor& cascade = tracker.cascade;
  GOMBF_CHECK(static_cast<int>(tracker.expression_names.size()) == cascade.num_expressions(),
              "tracker: {} expression names for {} expressions", tracker.expression_names.size(),
              cascade.num_expressions());
  GOMBF_CHECK(
      tracker.training_expressions.rows() == cascade.num_expressions() && tracker.training_expressions.cols() > 0,
      "tracker: the training expression set is {}x{}, expected {} rows and at least one column",
      tracker.training_expressions.rows(), tracker.training_expressions.cols(), cascade.num_expressions());
  Container container;
  container.magic = kTrackerMagic;
  container.version = kTrackerVersion;
  {
    ByteWriter w;
    w.Put<uint64_t>(tracker.model_fingerprint);
    w.Put<uint32_t>(static_cast<uint32_t>(tracker.expression_names.size()));
    for (const auto& name : tracker.expression_names) w.PutString(name);
    container.sections.push_back(MakeSection("HEAD", std::move(w)));
  }
  {
    ByteWriter w;
    cascade.options().Serialize(w, kTrackerVersion);
    container.sections.push_back(MakeSection("OPTS", std::move(w)));
  }
  {
    ByteWriter w;
    cascade.reference().Serialize(w);
    container.sections.push_back(MakeSection("FREF", std::move(w)));
  }
  {
    ByteWriter w;
    w.Put<uint32_t>(static_cast<uint32_t>(cascade.num_stages()));
    for (const auto& stage : cascade.stages()) stage.features.Serialize(w);
    container.sections.push_back(MakeSection("FEAT", std::move(w)));
  }
  {
    ByteWriter w;
    w.Put<uint32_t>(static_cast<uint32_t>(cascade.num_stages()));
    for (const auto& stage : cascade.stages()) stage.regressor.Serialize(w);
    container.sections.push_back(MakeSection("STGS", std::move(w)));
  }
  {
    ByteWriter w;
    w.PutMatrix(tracker.training_expressions);
    container.sections.push_back(MakeSection("TEXP", std::move(w)));
  }
  {
    ByteWriter w;
    w.Put<int32_t>(tracker.training.stages_planned);
    w.Put<uint64_t>(tracker.training.training_data_fingerprint);
    w.Put<int32_t>(tracker.training.training_images);
    w.Put<uint32_t>(static_cast<uint32_t>(tracker.training.data_files.size()));
    for (const auto& file : tracker.training.data_files) w.PutString(file);
    GOMBF_CHECK(tracker.training.stage_ridge_lambdas.size() == static_cast<size_t>(cascade.num_stages()),
                "tracker: {} stage λ values for {} stages", tracker.training.stage_ridge_lambdas.size(),
                cascade.num_stages());
    w.PutVector(tracker.training.stage_ridge_lambdas);
    w.Put<double>(tracker.training.pixel_origin);
    container.sections.push_back(MakeSection("TRST", std::move(w)));
  }
  return EncodeContainer(container);
}

void WriteTrackerFile(const std::filesystem::path& path, const TrainedTracker& tracker) {
  WriteFileAtomically(path, EncodeTrackerFile(tracker));
}

namespace {

// A copy of `tracker` whose cascade has `options` and the first `stages` of its stages, each passed
// through `convert`: what every tracker conversion shares.
TrainedTracker WithConvertedStages(const TrainedTracker& tracker, const CascadeOptions& options, int stages,
                                   const std::function<StageRegressor(const StageRegressor&)>& convert) {
  TrainedTracker copy = tracker;  // every other part as it is
  copy.cascade = CascadeRegressor(options, tracker.cascade.reference(), tracker.cascade.num_expressions());
  for (int s = 0; s < stages; ++s) {
    const CascadeRegressor::Stage& stage = tracker.cascade.stages()[s];
    copy.cascade.AddStage({stage.features, convert(stage.regressor)});
  }
  return copy;
}

}  // namespace

TrainedTracker TrackerWithLeafPrecision(const TrainedTracker& tracker, LeafPrecision precision) {
  CascadeOptions options = tracker.cascade.options();
  options.stage.leaf_precision = precision;
  return WithConvertedStages(tracker, options, tracker.cascade.num_stages(),
                             [precision](const StageRegressor& stage) { return stage.WithLeafPrecision(precision); });
}

TrainedTracker TrackerWithFirstStages(const TrainedTracker& tracker, int stages) {
  GOMBF_CHECK(stages >= 1 && stages <= tracker.cascade.num_stages(),
              "tracker: keeping {} stages of a tracker with {} (expected 1..{})", stages, tracker.cascade.num_stages(),
              tracker.cascade.num_stages());
  CascadeOptions options = tracker.cascade.options();
  options.stages = stages;
  TrainedTracker copy =
      WithConvertedStages(tracker, options, stages, [](const StageRegressor& stage) { return stage; });
  copy.training.stages_planned = stages;
  if (static_cast<int>(copy.training.stage_ridge_lambdas.size()) > stages)
    copy.training.stage_ridge_lambdas.resize(stages);
  return copy;
}

TrainedTracker DecodeTrackerFile(std::span<const uint8_t> bytes, const std::string& name) {
  // Section views into `bytes` (no copy of the 40 MB): each section is decoded straight from the file.
  const ContainerView container =
      DecodeContainerView(bytes, kTrackerMagic, kOldestTrackerVersion, kTrackerVersion, name);
  TrainedTracker tracker;
  {
    ByteReader r = container.SectionReader("HEAD", name);
    tracker.model_fingerprint = r.Get<uint64_t>();
    const uint32_t count = r.Get<uint32_t>();
    GOMBF_CHECK(count >= 1 && count <= 10000, "{} section HEAD: {} expression names", name, count);
    for (uint32_t i = 0; i < count; ++i) tracker.expression_names.push_back(r.GetString());
    r.ExpectEnd();
  }
  const int m = static_cast<int>(tracker.expression_names.size());
  CascadeOptions options;
  {
    ByteReader r = container.SectionReader("OPTS", name);
    options = CascadeOptions::Deserialize(r, container.version);
    r.ExpectEnd();
  }
  FeatureReference reference;
  {
    ByteReader r = container.SectionReader("FREF", name);
    reference = FeatureReference::Deserialize(r);
    r.ExpectEnd();
  }
  CascadeRegressor cascade(options, std::move(reference), m);
  std::vector<ShapeIndexedFeatures> features;
  {
    ByteReader r = container.SectionReader("FEAT", name);
    const uint32_t count = r.Get<uint32_t>();
    GOMBF_CHECK(count <= static_cast<uint32_t>(options.stages), "{} section FEAT: {} stages, the options plan {}", name,
                count, options.stages);
    for (uint32_t s = 0; s < count; ++s) features.push_back(ShapeIndexedFeatures::Deserialize(r));
    r.ExpectEnd();
  }
  {
    ByteReader r = container.SectionReader("STGS", name);
    const uint32_t count = r.Get<uint32_t>();
    GOMBF_CHECK(count == features.size(), "{} section STGS: {} stage regressors for {} feature sets", name, count,
                features.size());
    for (uint32_t s = 0; s < count; ++s) {
      CascadeRegressor::Stage stage{std::move(features[s]), StageRegressor::Deserialize(r)};
      try {
        cascade.AddStage(std::move(stage));
      } catch (const Error& e) {
        Fail("{}: {}", name, e.what());
      }
    }
    r.ExpectEnd();
  }
  tracker.cascade = std::move(cascade);
  {
    ByteReader r = container.SectionReader("TEXP", name);
    tracker.training_expressions = r.GetMatrix<double>(m, -1, "training expression set");
    GOMBF_CHECK(tracker.training_expressions.cols() > 0, "{} section TEXP: the training expression set is empty", name);
    // The training δ, like a .gds sample's expression (core/value_ranges.h).
    for (Eigen::Index c = 0; c < tracker.training_expressions.cols(); ++c)
      for (Eigen::Index r = 0; r < m; ++r)
        GOMBF_CHECK(kExpressionWeightRange.Contains(tracker.training_expressions(r, c)),
                    "{} section TEXP: training expression {} of image {} = {} is not in {}", name, r, c,
                    tracker.training_expressions(r, c), kExpressionWeightRange.ToString());
    r.ExpectEnd();
  }
  {
    ByteReader r = container.SectionReader("TRST", name);
    tracker.training.stages_planned = r.Get<int32_t>();
    tracker.training.training_data_fingerprint = r.Get<uint64_t>();
    tracker.training.training_images = r.Get<int32_t>();
    GOMBF_CHECK(tracker.training.training_images >= 0, "{} section TRST: {} training images", name,
                tracker.training.training_images);
    const uint32_t files = r.Get<uint32_t>();
    GOMBF_CHECK(files <= 100000, "{} section TRST: {} data files", name, files);
    for (uint32_t i = 0; i < files; ++i) tracker.training.data_files.push_back(r.GetString());
    GOMBF_CHECK(tracker.training.stages_planned == options.stages, "{} section TRST: {} stages planned, options say {}",
                name, tracker.training.stages_planned, options.stages);
    const size_t stages = static_cast<size_t>(tracker.cascade.num_stages());
    if (container.version >= 2) {
      tracker.training.stage_ridge_lambdas = r.GetVector<double>();
      GOMBF_CHECK(tracker.training.stage_ridge_lambdas.size() == stages,
                  "{} section TRST: {} stage λ values for {} stages", name, tracker.training.stage_ridge_lambdas.size(),
                  stages);
      for (double lambda : tracker.training.stage_ridge_lambdas)
        GOMBF_CHECK(std::isfinite(lambda) && lambda >= 0, "{} section TRST: stage λ {} is not a finite value >= 0",
                    name, lambda);
    } else {
      const bool refit = options.stage.kind == RegressorKind::kGombf && options.stage.global_refit;
      tracker.training.stage_ridge_lambdas.assign(stages, refit ? options.stage.ridge_lambda : 0.0);
    }
    if (container.version >= 3) {
      tracker.training.pixel_origin = r.Get<double>();
      GOMBF_CHECK(tracker.training.pixel_origin == 0 || tracker.training.pixel_origin == 1,
                  "{} section TRST: pixel origin {} (expected 0 or 1)", name, tracker.training.pixel_origin);
    }
    r.ExpectEnd();
  }
  return tracker;
}

TrainedTracker ReadTrackerFile(const std::filesystem::path& path) {
  CheckReadableFile(path, "tracker file");
  const MappedFile file(path);
  return DecodeTrackerFile(file.bytes(), path.string());
}

void CheckTrackerMatchesModel(const TrainedTracker& tracker, const FaceModel& model, const std::string& name,
                              std::optional<uint64_t> model_fingerprint) {
  const uint64_t fingerprint = model_fingerprint ? *model_fingerprint : model.Fingerprint();
  GOMBF_CHECK(tracker.model_fingerprint == fingerprint,
              "{}: the tracker was trained with face model {:016x}, but the given model is {:016x}; use the model "
              "the training labels were made with",
              name, tracker.model_fingerprint, fingerprint);
  GOMBF_CHECK(tracker.expression_names == model.expression_names,
              "{}: the tracker's {} expression names differ from the model's {}", name, tracker.expression_names.size(),
              model.expression_names.size());
}

TrainedTracker ReadTrackerFile(const std::filesystem::path& path, const FaceModel& model) {
  TrainedTracker tracker = ReadTrackerFile(path);
  CheckTrackerMatchesModel(tracker, model, path.string());
  return tracker;
}

}  // namespace gombf
