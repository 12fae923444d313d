#include "gombf/regression/cascade.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "gombf/core/error.h"
#include "gombf/core/thread_count.h"
#include "gombf/geometry/rotation.h"
#include "gombf/projection/contour.h"
#include "gombf/regression/detail/vector_kernels.h"

namespace gombf {

void CascadeOptions::Validate() const {
  stage.Validate();
  GOMBF_CHECK(stages >= 1 && stages <= 1000, "cascade options: stages = {} (expected 1..1000)", stages);
  GOMBF_CHECK(num_features >= 2 && num_features <= 65535, "cascade options: features = {} (expected 2..65535)",
              num_features);
  GOMBF_CHECK(std::isfinite(feature_radius) && feature_radius >= 0 && feature_radius <= 10,
              "cascade options: feature radius {} (expected 0..10 outer-eye distances)", feature_radius);
  // Summed in 64 bits: each count comes from a file, and two large ones overflowed int (found by
  // tracker_file_fuzz, UBSan).
  const int64_t total_starts = int64_t{random_expression_starts} + random_rotation_starts + random_translation_starts;
  GOMBF_CHECK(random_expression_starts >= 0 && random_rotation_starts >= 0 && random_translation_starts >= 0 &&
                  total_starts >= 1 && total_starts <= 10000,
              "cascade options: starts per image {}+{}+{} (each >= 0, total 1..10000)", random_expression_starts,
              random_rotation_starts, random_translation_starts);
  GOMBF_CHECK(std::isfinite(rotation_sigma_deg) && rotation_sigma_deg >= 0 && rotation_sigma_deg <= 90,
              "cascade options: rotation sigma {} deg (expected 0..90)", rotation_sigma_deg);
  GOMBF_CHECK(std::isfinite(translation_sigma_cm) && translation_sigma_cm >= 0 && translation_sigma_cm <= 100,
              "cascade options: translation sigma {} cm (expected 0..100)", translation_sigma_cm);
  GOMBF_CHECK(std::isfinite(translation_depth_sigma_fraction) && translation_depth_sigma_fraction >= 0 &&
                  translation_depth_sigma_fraction < 1,
              "cascade options: depth sigma fraction {} (expected 0..1)", translation_depth_sigma_fraction);
  GOMBF_CHECK(std::isfinite(expression_start_pose_fraction) && expression_start_pose_fraction >= 0 &&
                  expression_start_pose_fraction <= 2,
              "cascade options: expression-start pose share {} (expected 0..2)", expression_start_pose_fraction);
  GOMBF_CHECK(threads >= 0, "cascade options: threads = {} (0 means all cores)", threads);
}

// Every option that changes what training produces; `threads` does not, so it is not stored (a file
// is the same whatever the thread count).
void CascadeOptions::Serialize(ByteWriter& writer, uint32_t format_version) const {
  writer.Put<uint8_t>(static_cast<uint8_t>(stage.kind));
  writer.Put<int32_t>(stage.ferns_per_modality);
  writer.Put<int32_t>(stage.ferns);
  writer.Put<int32_t>(stage.depth);
  writer.Put<double>(stage.shrinkage);
  writer.Put<double>(stage.ridge_lambda);
  writer.Put<uint8_t>(static_cast<uint8_t>(stage.leaf_precision));
  writer.Put<int32_t>(stages);
  writer.Put<int32_t>(num_features);
  writer.Put<double>(feature_radius);
  writer.Put<int32_t>(random_expression_starts);
  writer.Put<int32_t>(random_rotation_starts);
  writer.Put<int32_t>(random_translation_starts);
  writer.Put<double>(rotation_sigma_deg);
  writer.Put<double>(translation_sigma_cm);
  writer.Put<double>(translation_depth_sigma_fraction);
  writer.Put<uint64_t>(seed);
  if (format_version >= 2) writer.PutVector(stage.ridge_lambda_candidates);
  if (format_version >= 3) {
    writer.Put<uint8_t>(stage.global_refit ? 1 : 0);
    writer.Put<uint8_t>(scale_free_targets ? 1 : 0);
    writer.Put<double>(expression_start_pose_fraction);
  }
  if (format_version >= 4) writer.Put<double>(stage.displacement_ridge_lambda);
}

CascadeOptions CascadeOptions::Deserialize(ByteReader& reader, uint32_t format_version) {
  CascadeOptions options;
  const uint8_t kind = reader.Get<uint8_t>();
  GOMBF_CHECK(kind <= static_cast<uint8_t>(RegressorKind::kEsr), "{}: unknown regressor kind {}", reader.context(),
              kind);
  options.stage.kind = static_cast<RegressorKind>(kind);
  options.stage.ferns_per_modality = reader.Get<int32_t>();
  options.stage.ferns = reader.Get<int32_t>();
  options.stage.depth = reader.Get<int32_t>();
  options.stage.shrinkage = reader.Get<double>();
  options.stage.ridge_lambda = reader.Get<double>();
  const uint8_t precision = reader.Get<uint8_t>();
  GOMBF_CHECK(precision <= static_cast<uint8_t>(LeafPrecision::kInt8), "{}: unknown leaf precision {}",
              reader.context(), precision);
  options.stage.leaf_precision = static_cast<LeafPrecision>(precision);
  options.stages = reader.Get<int32_t>();
  options.num_features = reader.Get<int32_t>();
  options.feature_radius = reader.Get<double>();
  options.random_expression_starts = reader.Get<int32_t>();
  options.random_rotation_starts = reader.Get<int32_t>();
  options.random_translation_starts = reader.Get<int32_t>();
  options.rotation_sigma_deg = reader.Get<double>();
  options.translation_sigma_cm = reader.Get<double>();
  options.translation_depth_sigma_fraction = reader.Get<double>();
  options.seed = reader.Get<uint64_t>();
  if (format_version >= 2) {
    const uint64_t candidates = reader.Get<uint64_t>();
    GOMBF_CHECK(candidates <= 16, "{}: {} ridge λ candidates (at most 16)", reader.context(), candidates);
    for (uint64_t i = 0; i < candidates; ++i) options.stage.ridge_lambda_candidates.push_back(reader.Get<double>());
  }
  options.scale_free_targets = false;  // formats 1–2 regressed D in pixels and t_z in cm
  options.expression_start_pose_fraction = 0;
  if (format_version >= 3) {
    const uint8_t refit = reader.Get<uint8_t>(), scale_free = reader.Get<uint8_t>();
    GOMBF_CHECK(refit <= 1 && scale_free <= 1, "{}: corrupt flags {} {}", reader.context(), refit, scale_free);
    options.stage.global_refit = refit == 1;
    options.scale_free_targets = scale_free == 1;
    options.expression_start_pose_fraction = reader.Get<double>();
  }
  if (format_version >= 4) options.stage.displacement_ridge_lambda = reader.Get<double>();  // else 0: λ's
  try {
    options.Validate();
  } catch (const Error& e) {
    Fail("{}: {}", reader.context(), e.what());
  }
  return options;
}

void CascadeRegressor::AddStage(Stage stage) {
  GOMBF_CHECK(stage.regressor.output_size() == layout().size(),
              "cascade: stage {} predicts {} values, the motion vector has {}", stages_.size() + 1,
              stage.regressor.output_size(), layout().size());
  GOMBF_CHECK(stage.features.size() == options_.num_features, "cascade: stage {} has {} feature points, expected {}",
              stages_.size() + 1, stage.features.size(), options_.num_features);
  stages_.push_back(std::move(stage));
}

void CascadeRegressor::PrepareBasis(const PersonalizedLandmarkBasis& basis, Workspace& workspace) const {
  const LandmarkBasis& full = basis.basis();
  GOMBF_CHECK(full.num_expressions() == num_expressions_,
              "cascade: the landmark basis has {} expressions, the tracker {}", full.num_expressions(),
              num_expressions_);
  if (workspace.cached_basis == &full && workspace.cached_identity.size() == basis.identity().size() &&
      workspace.cached_identity == basis.identity())
    return;
  workspace.cached_basis = &full;
  workspace.cached_identity = basis.identity();
  const int S = full.num_points();
  // Each coordinate block a multiple of the kernel's row alignment: the three together are too.
  const int padded_points = regression_detail::PaddedCombineRows(S);
  const int padded = 3 * padded_points;
  workspace.padded_points = padded_points;
  workspace.padded_rows = padded;
  const auto row_of = [&](int point, int coordinate) { return coordinate * padded_points + point; };
  workspace.expression_basis_f.assign(static_cast<size_t>(padded) * num_expressions_, 0.f);
  for (int c = 0; c < num_expressions_; ++c)
    for (int i = 0; i < S; ++i)
      for (int d = 0; d < 3; ++d)
        workspace.expression_basis_f[static_cast<size_t>(c) * padded + row_of(i, d)] =
            static_cast<float>(full.expression_basis()(3 * i + d, c));
  const Eigen::VectorXd identity_points = full.IdentityPoints(basis.identity());
  workspace.identity_points_f.assign(padded, 0.f);
  for (int i = 0; i < S; ++i)
    for (int d = 0; d < 3; ++d)
      workspace.identity_points_f[row_of(i, d)] = static_cast<float>(identity_points[3 * i + d]);
  workspace.image_x.assign(padded_points, 0.f);
  workspace.image_y.assign(padded_points, 0.f);
  workspace.depth.assign(padded_points, 0.f);
}

// The same composition as ProjectLandmarks (projection/face_projection.h), written against the
// workspace so the per-stage path allocates nothing, and in single precision (float rounding moves a
// landmark by ~1e-5 px, far below what matters; training and prediction both use these functions, so
// they agree exactly).
Landmarks2D CascadeRegressor::ProjectModelPoints(const float* points, const PersonalizedLandmarkBasis& basis,
                                                 const PinholeCamera& camera,
                                                 const Eigen::Ref<const Eigen::VectorXd>& motion_flat,
                                                 Workspace& workspace, LandmarkSelection* selection) const {
  const MotionLayout motion_layout = layout();
  const LandmarkBasis& full = basis.basis();
  const int rot = motion_layout.offset(Modality::kRotation);
  const int trans = motion_layout.offset(Modality::kTranslation);
  const int disp = motion_layout.offset(Modality::kDisplacement);
  const Eigen::Matrix3d R =
      CameraFromModelRotation(EulerAngles{motion_flat[rot], motion_flat[rot + 1], motion_flat[rot + 2]});
  regression_detail::RigidProjection projection;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) projection.R[3 * r + c] = static_cast<float>(R(r, c));
    projection.t[r] = static_cast<float>(motion_flat[trans + r]);
  }
  projection.focal_length_px = static_cast<float>(camera.focal_length_px);
  projection.cx = static_cast<float>(camera.cx);
  projection.cy = static_cast<float>(camera.cy);
  const int stride = workspace.padded_points;
  regression_detail::ProjectPoints(projection, points, points + stride, points + 2 * stride, full.num_points(),
                                   workspace.image_x.data(), workspace.image_y.data(), workspace.depth.data());
  const LandmarkSelection chosen =
      SelectLandmarkPointsInImage(full, workspace.image_x.data(), workspace.image_y.data(), workspace.depth.data(), R);
  if (selection) *selection = chosen;
  Landmarks2D landmarks;
  for (int i = 0; i < kNumLandmarks; ++i) {
    landmarks(0, i) = workspace.image_x[chosen[i]] + motion_flat[disp + 2 * i];
    landmarks(1, i) = workspace.image_y[chosen[i]] + motion_flat[disp + 2 * i + 1];
  }
  return landmarks;
}

Landmarks2D CascadeRegressor::CurrentLandmarks(const PersonalizedLandmarkBasis& basis, const PinholeCamera& camera,
                                               const Eigen::Ref<const Eigen::VectorXd>& motion_flat,
                                               Workspace& workspace, LandmarkSelection* selection) const {
  GOMBF_CHECK(motion_flat.size() == layout().size(), "cascade: motion vector has {} values, expected {}",
              motion_flat.size(), layout().size());
  PrepareBasis(basis, workspace);
  workspace.expression_f.resize(num_expressions_);
  for (int c = 0; c < num_expressions_; ++c) workspace.expression_f[c] = static_cast<float>(motion_flat[c]);
  workspace.points_f.resize(workspace.padded_rows);
  regression_detail::AffineColumnCombination(workspace.expression_basis_f.data(), workspace.padded_rows,
                                             num_expressions_, workspace.expression_f.data(), 1,
                                             workspace.identity_points_f.data(), workspace.points_f.data());
  return ProjectModelPoints(workspace.points_f.data(), basis, camera, motion_flat, workspace, selection);
}

namespace {
// Scale-free targets measure the face's scale by its depth t_z (pixels per cm at the face: f / t_z), kept
// away from 0 so a degenerate state cannot divide by zero.
constexpr double kMinDepthCm = 1.0;
}  // namespace

void CascadeRegressor::StageTarget(const Eigen::Ref<const Eigen::VectorXd>& truth,
                                   const Eigen::Ref<const Eigen::VectorXd>& current, const PinholeCamera& camera,
                                   float* target) const {
  const MotionLayout motion_layout = layout();
  for (Eigen::Index k = 0; k < truth.size(); ++k) target[k] = static_cast<float>(truth[k] - current[k]);
  if (!options_.scale_free_targets) return;
  const int depth = motion_layout.offset(Modality::kTranslation) + 2;
  const double current_depth = std::max(current[depth], kMinDepthCm);
  const double cm_per_pixel = current_depth / camera.focal_length_px;
  target[depth] = static_cast<float>((truth[depth] - current[depth]) / current_depth);
  const int disp = motion_layout.offset(Modality::kDisplacement),
            length = motion_layout.length(Modality::kDisplacement);
  for (int k = disp; k < disp + length; ++k) target[k] = static_cast<float>((truth[k] - current[k]) * cm_per_pixel);
}

void CascadeRegressor::AddStageOutput(const float* delta, const PinholeCamera& camera,
                                      Eigen::Ref<Eigen::VectorXd> motion_flat) const {
  const MotionLayout motion_layout = layout();
  const int size = motion_layout.size();
  if (!options_.scale_free_targets) {
    for (int k = 0; k < size; ++k) motion_flat[k] += delta[k];
    return;
  }
  const int depth = motion_layout.offset(Modality::kTranslation) + 2;
  const int disp = motion_layout.offset(Modality::kDisplacement),
            length = motion_layout.length(Modality::kDisplacement);
  // Both scales from the state before this stage, as StageTarget measured them.
  const double current_depth = std::max(motion_flat[depth], kMinDepthCm);
  const double pixels_per_cm = camera.focal_length_px / current_depth;
  for (int k = 0; k < disp; ++k) motion_flat[k] += k == depth ? delta[k] * current_depth : delta[k];
  for (int k = disp; k < disp + length; ++k) motion_flat[k] += delta[k] * pixels_per_cm;
  for (int k = disp + length; k < size; ++k) motion_flat[k] += delta[k];
}

void CascadeRegressor::ApplyStage(int stage, const cv::Mat& grey_image, const PersonalizedLandmarkBasis& basis,
                                  const PinholeCamera& camera, Eigen::VectorXd& motion_flat,
                                  Workspace& workspace) const {
  GOMBF_CHECK(stage >= 0 && stage < num_stages(), "cascade: stage {} of {}", stage, num_stages());
  const Stage& s = stages_[stage];
  const Landmarks2D landmarks = CurrentLandmarks(basis, camera, motion_flat, workspace);
  workspace.pixels.resize(s.features.size());
  s.features.Extract(grey_image, landmarks, workspace.pixels.data());
  workspace.delta.assign(motion_flat.size(), 0.f);
  s.regressor.PredictAdd(workspace.pixels.data(), workspace.delta.data());
  AddStageOutput(workspace.delta.data(), camera, motion_flat);
}

MotionVector CascadeRegressor::Predict(const cv::Mat& grey_image, const PersonalizedLandmarkBasis& basis,
                                       const PinholeCamera& camera, const MotionVector& start,
                                       LandmarkSelection* selection, Workspace* workspace, int max_stages,
                                       int first_stage) const {
  GOMBF_CHECK(start.num_expressions() == num_expressions_, "cascade: the start has {} expressions, the tracker {}",
              start.num_expressions(), num_expressions_);
  GOMBF_CHECK(grey_image.type() == CV_8UC1 && !grey_image.empty(), "cascade: the image must be 8-bit grey");
  Workspace local;
  Workspace& work = workspace ? *workspace : local;
  work.current = start.flat();
  GOMBF_CHECK(first_stage >= 0, "cascade: first stage {} (expected >= 0)", first_stage);
  const int count = max_stages < 0 ? num_stages() : std::min(max_stages, num_stages());
  for (int s = first_stage; s < count; ++s) ApplyStage(s, grey_image, basis, camera, work.current, work);
  if (selection) CurrentLandmarks(basis, camera, work.current, work, selection);
  return MotionVector(num_expressions_, work.current);
}

void CascadeRegressor::BatchModelPoints(const Eigen::MatrixXd& results, int begin, int end,
                                        Workspace& workspace) const {
  const int count = end - begin;
  workspace.expression_f.resize(static_cast<size_t>(count) * num_expressions_);
  workspace.points_f.resize(static_cast<size_t>(count) * workspace.padded_rows);
  for (int k = 0; k < count; ++k)
    for (int c = 0; c < num_expressions_; ++c)
      workspace.expression_f[static_cast<size_t>(k) * num_expressions_ + c] = static_cast<float>(results(c, begin + k));
  regression_detail::AffineColumnCombination(workspace.expression_basis_f.data(), workspace.padded_rows,
                                             num_expressions_, workspace.expression_f.data(), count,
                                             workspace.identity_points_f.data(), workspace.points_f.data());
}

void CascadeRegressor::RunStartsStageByStage(const cv::Mat& grey_image, const PersonalizedLandmarkBasis& basis,
                                             const PinholeCamera& camera, Eigen::MatrixXd& results, int begin, int end,
                                             int first_stage, int end_stage, Workspace& workspace,
                                             Landmarks2D* final_landmarks) const {
  const int count = end - begin;
  if (count <= 0) return;
  const int P = layout().size();
  PrepareBasis(basis, workspace);
  const size_t rows = workspace.padded_rows;
  for (int stage_index = first_stage; stage_index < end_stage; ++stage_index) {
    const Stage& stage = stages_[stage_index];
    // All the batch's model points in one pass over the basis, each start's landmarks, then all their
    // pixels at once, feature-major as the stage's node tests read them.
    BatchModelPoints(results, begin, end, workspace);
    workspace.batch_landmarks.resize(count);
    for (int k = 0; k < count; ++k)
      workspace.batch_landmarks[k] = ProjectModelPoints(workspace.points_f.data() + k * rows, basis, camera,
                                                        results.col(begin + k), workspace, nullptr);
    const int stride = StageRegressor::FeatureMajorStride(count);
    workspace.batch_pixels.resize(static_cast<size_t>(stage.features.size()) * stride);
    stage.features.ExtractBatch(grey_image, workspace.batch_landmarks, workspace.batch_pixels.data(), stride,
                                workspace.feature_scratch);
    workspace.batch_delta.assign(static_cast<size_t>(count) * P, 0.f);
    stage.regressor.PredictAddFeatureMajor(workspace.batch_pixels.data(), stride, count, workspace.batch_delta.data(),
                                           workspace.scratch);
    for (int k = 0; k < count; ++k)
      AddStageOutput(workspace.batch_delta.data() + static_cast<size_t>(k) * P, camera, results.col(begin + k));
  }
  if (final_landmarks) {
    BatchModelPoints(results, begin, end, workspace);
    for (int k = 0; k < count; ++k)
      final_landmarks[begin + k] = ProjectModelPoints(workspace.points_f.data() + k * rows, basis, camera,
                                                      results.col(begin + k), workspace, nullptr);
  }
}

MotionVector CascadeRegressor::PredictMany(const cv::Mat& grey_image, const PersonalizedLandmarkBasis& basis,
                                           const PinholeCamera& camera, std::span<const MotionVector> starts,
                                           LandmarkSelection* selection, Workspace* workspace,
                                           std::vector<MotionVector>* results_per_start, int threads,
                                           std::vector<Landmarks2D>* landmarks_per_start, int end_stage,
                                           int first_stage) const {
  GOMBF_CHECK(!starts.empty(), "cascade: PredictMany needs at least one start");
  GOMBF_CHECK(grey_image.type() == CV_8UC1 && !grey_image.empty(), "cascade: the image must be 8-bit grey");
  for (const MotionVector& start : starts)
    GOMBF_CHECK(start.num_expressions() == num_expressions_, "cascade: a start has {} expressions, the tracker {}",
                start.num_expressions(), num_expressions_);
  Workspace local;
  Workspace& work = workspace ? *workspace : local;
  GOMBF_CHECK(first_stage >= 0, "cascade: first stage {} (expected >= 0)", first_stage);
  const int stages_to_run = end_stage < 0 ? num_stages() : std::min(end_stage, num_stages());
  const int count = static_cast<int>(starts.size());
  const int workers = std::max(1, std::min(ResolveThreadCount(threads), count));
  work.results.resize(layout().size(), count);
  for (int k = 0; k < count; ++k) work.results.col(k) = starts[k].flat();
  if (static_cast<int>(work.per_thread.size()) < workers) work.per_thread.resize(workers);
  if (landmarks_per_start) landmarks_per_start->resize(count);
  Landmarks2D* final_landmarks = landmarks_per_start ? landmarks_per_start->data() : nullptr;
  if (workers == 1) {
    RunStartsStageByStage(grey_image, basis, camera, work.results, 0, count, first_stage, stages_to_run, work,
                          final_landmarks);
  } else {
    // Each worker takes a contiguous share of the starts. Exceptions must not leave an OpenMP region:
    // keep the first message and rethrow after it.
    std::string failure;
#pragma omp parallel for num_threads(workers) schedule(static)
    for (int w = 0; w < workers; ++w) {
      try {
        RunStartsStageByStage(grey_image, basis, camera, work.results, w * count / workers, (w + 1) * count / workers,
                              first_stage, stages_to_run, work.per_thread[w], final_landmarks);
      } catch (const std::exception& e) {
#pragma omp critical(gombf_predict_many)
        if (failure.empty()) failure = e.what();
      }
    }
    if (!failure.empty()) throw Error(failure);
  }
  work.sum.setZero(layout().size());
  for (int k = 0; k < count; ++k) work.sum += work.results.col(k);
  work.current = work.sum / static_cast<double>(count);
  if (results_per_start) {
    results_per_start->resize(count);
    for (int k = 0; k < count; ++k) (*results_per_start)[k] = MotionVector(num_expressions_, work.results.col(k));
  }
  if (selection) CurrentLandmarks(basis, camera, work.current, work, selection);
  return MotionVector(num_expressions_, work.current);
}

}  // namespace gombf
