// Temporal smoothing of the tracker's outputs: the One Euro filter (Casiez, Roussel, Vogel, "1€ Filter: A
// Simple Speed-based Low-pass Filter for Noisy Input in Interactive Systems", CHI 2012).
//
// Per sample x_i at time T_i (seconds), with T_e = T_i − T_{i−1} taken from the frames' timestamps:
//   α(f_c) = 1 / (1 + τ/T_e),  τ = 1 / (2π f_c)                    (an exponential low-pass at cutoff f_c)
//   dx_i  = (x_i − x̂_{i−1}) / T_e,   dx̂_i = dx̂_{i−1} + α(d_cutoff)·(dx_i − dx̂_{i−1})
//   f_c   = min_cutoff + β·|dx̂_i|,   x̂_i  = x̂_{i−1} + α(f_c)·(x_i − x̂_{i−1})
// A slow signal is cut at min_cutoff (jitter removed), a fast one at a higher cutoff (less lag).
//
// With `predict` (our extension, for motion that keeps its speed over a few frames) the low-pass acts on
// the surprise around a constant-velocity prediction instead of on the step from the last value:
//   p_i = x̂_{i−1} + dx̂_{i−1}·T_e,   f_c = min_cutoff + β·|x_i − p_i| / T_e,   x̂_i = p_i + α(f_c)·(x_i − p_i),
//   dx̂_i = dx̂_{i−1} + α(d_cutoff)·((x̂_i − x̂_{i−1}) / T_e − dx̂_{i−1}).
// A steady movement is then followed without lag while the jitter around it is still cut; a start or a
// stop is a surprise, which opens the filter. The rotation filter does the same on SO(3).
//
// OutputSmoother applies it to a FrameResult after the tracker (post-processing only: the tracker's own
// next-frame state never sees it; the paper does no smoothing). Channel groups, each with its own
// parameters (OutputSmoothingOptions, named by kSmoothingGroups):
//   * expression δ: one filter per blendshape (speed in weight units per second);
//   * rotation: on SO(3), not on Euler angles — the step from the previous filtered rotation R̂ to the new
//     one is its log map v = log(R̂ᵀR) (axis·angle, |v| ≤ π), the filtered rotation is R̂·exp(α·v), the
//     speed is the filtered angular velocity |v/T_e| (rad/s); a yaw crossing ±180° is a small step;
//   * translation t: one 3D filter, speed |dt̂/dt| in cm/s;
//   * landmarks: the 68 reported points, split (LandmarkOneEuroFilter) into the face's 2D motion in the
//     image (group face_motion: centroid, in-plane rotation, scale) and its shape in the face's own frame
//     (group landmarks: one 2D filter per point; the displacements D of the motion vector, pixels too, take
//     the same parameters); speeds in outer-eye distances per second (of the frame's raw landmarks), so the
//     parameters do not depend on the face's size in pixels.
// The landmarks are filtered as their own channel (not re-projected from the filtered pose), so they stay
// what the tracker saw, only steadier.
//
// State is dropped (Reset) on a frame without a face and on every (re-)initialization
// (ResultOrigin::kInitialized): the first frame of a track passes through unchanged.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <array>
#include <string_view>

#include "gombf/core/landmarks.h"
#include "gombf/tracking/frame_result.h"

namespace gombf {

struct OneEuroParameters {
  double min_cutoff_hz = 1.0;         // cutoff of a still signal
  double beta = 0.0;                  // cutoff increase per unit of speed (units per second) of the channel
  double derivative_cutoff_hz = 1.0;  // cutoff of the speed estimate
  bool predict = false;               // low-pass around a constant-velocity prediction (see above)
  // Fails naming `channel` and the parameter: cutoffs finite in (0, 1000] Hz, β finite in [0, 1e6].
  void Validate(std::string_view channel) const;
  nlohmann::json ToJson() const;
};

// The smoothing factor of an exponential low-pass at `cutoff_hz` for a sample interval `dt_seconds`.
double OneEuroAlpha(double cutoff_hz, double dt_seconds);

// A One Euro filter over a vector whose coordinates come in groups of `group_size` consecutive values (a
// 2D point: 2, a translation: 3, independent scalars: 1). Each group has one cutoff, from the norm of its
// filtered velocity, so a point is smoothed the same way whatever direction it moves in.
class OneEuroFilter {
 public:
  explicit OneEuroFilter(OneEuroParameters parameters, int group_size = 1);
  // The filtered value of sample `x` taken `dt_seconds` (> 0) after the previous one (ignored for the
  // first sample after construction or Reset, which passes through and fixes the size: a multiple of
  // the group size). The velocity norm is divided by `speed_unit` (> 0) before β multiplies it
  // (landmarks: the outer-eye distance in pixels).
  Eigen::VectorXd Filter(const Eigen::VectorXd& x, double dt_seconds, double speed_unit = 1.0);
  void Reset() { has_state_ = false; }
  bool has_state() const { return has_state_; }
  const OneEuroParameters& parameters() const { return parameters_; }

 private:
  OneEuroParameters parameters_;
  int group_size_;
  bool has_state_ = false;
  Eigen::VectorXd value_, velocity_;
};

// The One Euro filter on 68 landmarks, split into the face's 2D motion and its shape. Each frame's points
// are x_j = c + s·R(φ)·y_j: c their centroid, s their RMS distance from it, φ the in-plane angle from the
// track's first frame (Procrustes), y the shape at the first frame's scale. The motion m = (c, s₀·φ,
// s₀·ln(s/s₀)), pixels all (s₀ the first frame's s, so an angle or a scale change weighs as far as it moves
// the points), is one filter group (parameters `motion`); the shape one group per point (`shape`). A head
// that moves fast then moves the shape filter's input not at all, so its low cutoff keeps removing the
// jitter, while the motion filter (best with `predict`) follows the movement.
class LandmarkOneEuroFilter {
 public:
  LandmarkOneEuroFilter(OneEuroParameters shape, OneEuroParameters motion);
  // The filtered points of a sample `dt_seconds` after the previous one (the first after construction or
  // Reset passes through and becomes the reference); speeds are divided by `eye_distance_px` (> 0).
  Landmarks2D Filter(const Landmarks2D& points, double dt_seconds, double eye_distance_px);
  void Reset();
  bool has_state() const { return shape_.has_state(); }

 private:
  OneEuroFilter shape_, motion_;
  Landmarks2D reference_centred_;  // the first frame's points minus their centroid
  double reference_scale_ = 1;     // s₀
  double previous_angle_ = 0;      // φ of the last frame, to unwrap the next one
};

// The One Euro filter on rotations (SO(3)), as described above.
class RotationOneEuroFilter {
 public:
  explicit RotationOneEuroFilter(OneEuroParameters parameters);
  Eigen::Matrix3d Filter(const Eigen::Matrix3d& rotation, double dt_seconds);
  void Reset() { has_state_ = false; }
  bool has_state() const { return has_state_; }

 private:
  OneEuroParameters parameters_;
  bool has_state_ = false;
  Eigen::Matrix3d value_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d angular_velocity_ = Eigen::Vector3d::Zero();  // rad/s, in the filtered rotation's own axes
};

// The parameters of each channel group. face_motion was tuned on the tracking benchmark's afw pseudo-videos,
// both speeds (the rule: the largest shake reduction on the worse of the two speeds with the median error
// up by at most 2% on each), and checked on pseudo-videos of held-out helen faces (README "Smoothing and
// calibration"). Those faces never change shape, so they cannot tune the shape filter (landmarks): it keeps
// the parameters tuned before the split, as do rotation, translation and expression, which have no ground
// truth there; those three take the landmarks' cutoffs with β converted to their units — a head turn of 1 rad moves the
// landmarks about one outer-eye distance, which is about 9 cm of translation, and a full expression
// (Δδ = 1) about half of one.
struct OutputSmoothingOptions {
  OneEuroParameters expression{.min_cutoff_hz = 0.5, .beta = 8.0, .derivative_cutoff_hz = 1.0};
  OneEuroParameters rotation{.min_cutoff_hz = 0.5, .beta = 16.0, .derivative_cutoff_hz = 1.0};
  OneEuroParameters translation{.min_cutoff_hz = 0.5, .beta = 1.8, .derivative_cutoff_hz = 1.0};
  OneEuroParameters landmarks{.min_cutoff_hz = 0.5, .beta = 16.0, .derivative_cutoff_hz = 1.0};
  OneEuroParameters face_motion{.min_cutoff_hz = 2.0, .beta = 16.0, .derivative_cutoff_hz = 16.0, .predict = true};
  void Validate() const;          // fails naming the group and the parameter
  nlohmann::json ToJson() const;  // {"filter": "one-euro", "expression": {...}, ..., "face_motion": {...}}
};

// The channel groups by name (CLI flags --smooth-<name>-..., track-vs-dlib --smooth-variant, JSON), with
// the unit of speed β multiplies, in one table.
struct SmoothingGroup {
  std::string_view name;        // "face_motion" (flags spell it face-motion)
  std::string_view speed_unit;  // "radians": β is Hz per radian per second
  OneEuroParameters OutputSmoothingOptions::*parameters;
};
inline constexpr std::array<SmoothingGroup, 5> kSmoothingGroups{{
    {"expression", "blendshape weight units", &OutputSmoothingOptions::expression},
    {"rotation", "radians", &OutputSmoothingOptions::rotation},
    {"translation", "cm", &OutputSmoothingOptions::translation},
    {"landmarks", "outer-eye distances (the shape, in the face's frame)", &OutputSmoothingOptions::landmarks},
    {"face_motion", "outer-eye distances (the face's 2D motion)", &OutputSmoothingOptions::face_motion},
}};

// Smooths the tracker's per-frame results; one instance per video / camera stream (it keeps state).
// Usable by the track session and by bindings: feed every frame's result in order.
class OutputSmoother {
 public:
  explicit OutputSmoother(OutputSmoothingOptions options = {});

  // The smoothed copy of `raw`, taken at `timestamp_ms` (must increase from frame to frame while a track
  // lasts; a frame whose timestamp is not after the previous one fails with gombf::Error). A failed frame
  // is returned unchanged and resets the filters; an initialized frame resets them and passes through.
  FrameResult Apply(const FrameResult& raw, double timestamp_ms);
  FrameResult Apply(const FrameResult& raw) { return Apply(raw, raw.timestamp_ms); }
  // Forget the state (a new video, a seek): the next frame passes through.
  void Reset();

  const OutputSmoothingOptions& options() const { return options_; }

 private:
  OutputSmoothingOptions options_;
  int num_expressions_ = -1;
  bool has_state_ = false;
  double previous_timestamp_ms_ = 0;
  int64_t previous_frame_ = 0;
  OneEuroFilter expression_, translation_, displacement_;
  LandmarkOneEuroFilter landmarks_;
  RotationOneEuroFilter rotation_;
};

}  // namespace gombf
