// GoMBF-Cascade (paper Eq. 9, IV.C): T stages, each a StageRegressor fed with shape-indexed pixels
// extracted at the current landmarks (projected model + D). This header is the contract between the
// regression layer and the tracker.
#pragma once

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "gombf/core/binary_file.h"
#include "gombf/geometry/camera.h"
#include "gombf/geometry/motion_vector.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/projection/face_projection.h"
#include "gombf/regression/shape_indexed_features.h"
#include "gombf/regression/stage_regressor.h"

namespace gombf {

struct CascadeOptions {
  // The cascade's ridge λ was chosen on validation data (helen-train → afw, README "Results"): relative
  // λ = 10 generalises best there, 0.1 (StageOptions' own default) over-fits a HELEN-sized set.
  StageOptions stage = [] {
    StageOptions options;
    options.ridge_lambda = 10.0;
    return options;
  }();
  // T. The paper's 10 stopped short on real faces in motion: 15 (with the tracker's starts merged after
  // stage 8, TrackerOptions::merge_starts_after) lowered the afw tracking benchmark's failures from 11.8 /
  // 13.0% to 10.1 / 10.1% and raised AUC@0.08 from 0.402 / 0.410 to 0.413 / 0.428 (gentle / fast), and
  // did so on the helen hold-out videos too (README "Tracking benchmark"); 20 added ≤ 0.006 AUC.
  int stages = 15;
  int num_features = 600;  // M shape-indexed feature points per stage
  // Feature points are sampled in a disc of this radius around a landmark of the mean shape, in
  // outer-eye distances (see shape_indexed_features.h).
  double feature_radius = 0.25;
  // Training pairs per image (IV.C.1): random expression / rotation / translation starts, D = 0.
  int random_expression_starts = 30;
  int random_rotation_starts = 8;
  int random_translation_starts = 8;
  double rotation_sigma_deg = 5.0;  // σ of each Euler angle perturbation
  // σ of the x and y translation perturbation in cm (a face is ~9 cm between the outer eye corners, so
  // this is a fixed fraction of the face size at any distance); z is perturbed by
  // N(0, translation_depth_sigma_fraction · t_z), i.e. a relative change of the face's image scale.
  double translation_sigma_cm = 1.0;
  double translation_depth_sigma_fraction = 0.05;
  // The random-expression starts also get pose noise (rotation, translation, depth) at this share of the
  // σs above (tracker format 3; 0 in older files: exact pose, the paper). At run time the pose of a
  // frame's start is never exact, so the ferns that refine expression learn to do it under pose error.
  double expression_start_pose_fraction = 0.5;
  // Targets in the face's own scale (tracker format 3): a stage predicts D in cm at the face's depth
  // (pixels × t_z / f) and t_z as a relative change (Δt_z / t_z), so what a fern leaf learnt on a face
  // 115 px wide applies unchanged to one 60 px wide. False: D in pixels and t_z in cm (formats 1–2).
  bool scale_free_targets = true;
  uint64_t seed = 1;
  int threads = 0;        // 0: all cores; results do not depend on it
  void Validate() const;  // fails naming the bad option

  int starts_per_image() const { return random_expression_starts + random_rotation_starts + random_translation_starts; }
  // `format_version`: the .gmbf version being written / read (version 1 has no λ candidates; version 3
  // added global_refit and scale_free_targets, which read as true and false from older files).
  void Serialize(ByteWriter& writer, uint32_t format_version) const;
  static CascadeOptions Deserialize(ByteReader& reader, uint32_t format_version);
};

// The trained cascade plus everything prediction needs.
class CascadeRegressor {
 public:
  struct Stage {
    ShapeIndexedFeatures features;  // M points, re-sampled per stage
    StageRegressor regressor;
  };

  // Reusable buffers for the per-frame path: after the first call with a given model size, Predict and
  // PredictMany allocate nothing. One per thread.
  struct Workspace {
    ProjectionWorkspace projection;
    Eigen::VectorXd expression;         // m_exp
    Eigen::Matrix3Xd points_in_cam;     // 3×S
    std::vector<uint8_t> pixels;        // M
    std::vector<float> delta;           // P
    Eigen::VectorXd current;            // P
    Eigen::VectorXd sum;                // P, for PredictMany
    Eigen::MatrixXd results;            // P × L, for PredictMany (each start's result, in start order)
    std::vector<Workspace> per_thread;  // PredictMany's workers when threads > 1
    // A single-precision copy of the personalised landmark basis, rebuilt when the basis or the
    // identity changes: the model points are one (3S × m_exp) matrix-vector product per stage and start
    // (regression_detail::AffineColumnCombination), rows padded to its alignment.
    const LandmarkBasis* cached_basis = nullptr;
    Eigen::VectorXd cached_identity;
    // Rows are coordinate-major: the S x's, the S y's, the S z's, each block padded to padded_points.
    int padded_points = 0;                       // S rounded up
    int padded_rows = 0;                         // 3 · padded_points
    std::vector<float> expression_basis_f;       // padded_rows × m_exp, column-major
    std::vector<float> identity_points_f;        // padded_rows
    std::vector<float> expression_f;             // m_exp per start
    std::vector<float> points_f;                 // padded_rows per start
    std::vector<float> image_x, image_y, depth;  // padded_points: the points projected
    // PredictMany's stage-by-stage pass over a batch of starts.
    std::vector<Landmarks2D> batch_landmarks;  // starts
    std::vector<uint8_t> batch_pixels;         // M × stride, feature-major (ExtractBatch)
    std::vector<float> batch_delta;            // starts × P
    ShapeIndexedFeatures::BatchScratch feature_scratch;
    StageRegressor::PredictionScratch scratch;
  };

  CascadeRegressor() = default;
  CascadeRegressor(CascadeOptions options, FeatureReference reference, int num_expressions)
      : options_(std::move(options)), reference_(std::move(reference)), num_expressions_(num_expressions) {}

  const CascadeOptions& options() const { return options_; }
  const FeatureReference& reference() const { return reference_; }
  int num_stages() const { return static_cast<int>(stages_.size()); }
  int num_expressions() const { return num_expressions_; }
  MotionLayout layout() const { return {num_expressions_}; }
  const std::vector<Stage>& stages() const { return stages_; }
  void AddStage(Stage stage);

  // Runs all stages from `start` on a grey 8-bit image and returns the result: per stage, the landmarks
  // of the current P (projected model landmarks, contour re-selected for the current pose, plus D), the
  // stage's pixels at them, P += the stage's ΔP. `selection` (may be null) receives the contour choice,
  // re-selected for the returned P. Runs stages [first_stage, max_stages) (`max_stages` < 0: to the
  // last), so a start merged from others part-way (PredictMany's `end_stage`) can finish the cascade.
  MotionVector Predict(const cv::Mat& grey_image, const PersonalizedLandmarkBasis& basis, const PinholeCamera& camera,
                       const MotionVector& start, LandmarkSelection* selection, Workspace* workspace = nullptr,
                       int max_stages = -1, int first_stage = 0) const;

  // The mean of Predict over several starts (the tracker's L starts, paper IV.C.2). Euler angles are
  // averaged component-wise (the results of one frame differ by a few degrees at most). `selection`
  // receives the contour choice for the mean; `results_per_start` (if given) each start's own result,
  // in start order, and `landmarks_per_start` (if given) the landmarks of each start's result (equal
  // to CurrentLandmarks of it, computed in the same batched pass). `threads` > 1 (0: all cores) runs
  // the starts in parallel with OpenMP; the result is the same for any thread count (the mean is
  // summed in start order).
  //
  // The starts go through the cascade together, stage by stage: each stage computes the model points
  // of all of them in one pass over the basis and sums the leaves fern by fern over all of them
  // (StageRegressor::PredictAddBatch). Each start's arithmetic is Predict's, so every result equals
  // Predict's bit for bit; it is 2-3 times faster than L calls of Predict (README, "Results").
  //
  // Only stages [first_stage, end_stage) run (`end_stage` < 0: to the last), for merged starts: every
  // start stops part-way, and the caller continues from the starts it keeps.
  MotionVector PredictMany(const cv::Mat& grey_image, const PersonalizedLandmarkBasis& basis,
                           const PinholeCamera& camera, std::span<const MotionVector> starts,
                           LandmarkSelection* selection, Workspace* workspace = nullptr,
                           std::vector<MotionVector>* results_per_start = nullptr, int threads = 1,
                           std::vector<Landmarks2D>* landmarks_per_start = nullptr, int end_stage = -1,
                           int first_stage = 0) const;

  // A stage's regression target for a pair at `current` with truth `truth` (P values): P̂ − P, with
  // D and t_z in the face's scale when options().scale_free_targets. For θ this is the difference of
  // the Euler angles (not the relative rotation): starts are within a few σ_θ of the truth, far from
  // the Euler singularity at ±90° pitch, where the two agree to first order.
  void StageTarget(const Eigen::Ref<const Eigen::VectorXd>& truth, const Eigen::Ref<const Eigen::VectorXd>& current,
                   const PinholeCamera& camera, float* target) const;
  // Adds a stage's output (P floats, as StageTarget encodes it) to `motion_flat`.
  void AddStageOutput(const float* delta, const PinholeCamera& camera, Eigen::Ref<Eigen::VectorXd> motion_flat) const;

  // Applies stage `stage` once in place: the building block of Predict, also used by the trainer.
  void ApplyStage(int stage, const cv::Mat& grey_image, const PersonalizedLandmarkBasis& basis,
                  const PinholeCamera& camera, Eigen::VectorXd& motion_flat, Workspace& workspace) const;

  // The 68 landmarks (with D) for a flat motion vector, contour re-selected; no allocation.
  Landmarks2D CurrentLandmarks(const PersonalizedLandmarkBasis& basis, const PinholeCamera& camera,
                               const Eigen::Ref<const Eigen::VectorXd>& motion_flat, Workspace& workspace,
                               LandmarkSelection* selection = nullptr) const;

  // Stored by tracker_file.h (.gmbf), one section per part.
 private:
  // Checks the basis against the tracker and refreshes the workspace's float copy of it.
  void PrepareBasis(const PersonalizedLandmarkBasis& basis, Workspace& workspace) const;
  // The 68 landmarks (with D) of motion_flat from its model points (padded_rows floats laid out as
  // PrepareBasis' copy), contour re-selected for the pose.
  Landmarks2D ProjectModelPoints(const float* points, const PersonalizedLandmarkBasis& basis,
                                 const PinholeCamera& camera, const Eigen::Ref<const Eigen::VectorXd>& motion_flat,
                                 Workspace& workspace, LandmarkSelection* selection) const;
  // Runs results' columns [begin, end) (each a start's flat P) through stages [first_stage, end_stage),
  // stage by stage:
  // all the batch's pixels, then one batched leaf pass (StageRegressor::PredictAddBatch). Each start's
  // arithmetic is Predict's, so the results equal Predict's bit for bit. final_landmarks (if not
  // null) gets the landmarks of results' columns [begin, end) at the end, at indices [begin, end).
  void RunStartsStageByStage(const cv::Mat& grey_image, const PersonalizedLandmarkBasis& basis,
                             const PinholeCamera& camera, Eigen::MatrixXd& results, int begin, int end, int first_stage,
                             int end_stage, Workspace& workspace, Landmarks2D* final_landmarks) const;
  // The model points of results' columns [begin, end) into workspace.points_f (PrepareBasis first).
  void BatchModelPoints(const Eigen::MatrixXd& results, int begin, int end, Workspace& workspace) const;

  CascadeOptions options_;
  FeatureReference reference_;
  int num_expressions_ = 0;
  std::vector<Stage> stages_;
};

}  // namespace gombf
