// Per-person landmark calibration: the tracker's landmarks are the fitted model's projection plus the
// regressed 2D displacements D, and on faces the cascade never trained on, part of what D should supply
// is the same on every frame of one person (how their eyes, nostrils, lips and jaw line differ from
// what the ICT identity space can fit). A landmark detector sees that person-specific part on every
// frame it runs on; the tracker's D does not. So on the first `frames` tracked frames of a video the
// landmark detector (dlib) also runs where the track is, and the mean difference between its points
// and the tracker's becomes a correction added to every later tracked frame's landmarks.
//
// The correction lives in the model frame so it turns, scales and moves with the head: a difference of
// r pixels on landmark k at depth t_z is the camera-plane offset r·t_z/f (weak perspective: the face's
// depth range is small against its distance), rotated into the model frame by R_cam_from_modelᵀ; a
// later frame with pose (R', t_z') gets f/t_z' · (R'·o)_xy back. Observations where the detector and
// the tracker disagree by more than `max_disagreement` outer-eye distances on average are left out
// (one of them is off the face); after 2 × `frames` offered frames it stops, and the correction then
// needs at least half of `frames` accepted.
#pragma once

#include <Eigen/Core>

#include "gombf/core/landmarks.h"

namespace gombf {

// Defaults chosen on the afw tracking benchmark and checked on the helen hold-out videos, with the
// shipped dlib and with one trained without those faces (README "Per-person landmark calibration").
struct LandmarkCalibrationOptions {
  int frames = 10;                 // tracked frames observed by the landmark detector (0: no calibration)
  double weight = 0.4;             // share of the measured difference that is applied
  double max_disagreement = 0.06;  // outer-eye distances: an observation further apart is left out
  void Validate() const;           // fails naming the bad option
};

class LandmarkCalibration {
 public:
  explicit LandmarkCalibration(const LandmarkCalibrationOptions& options = {});

  // Still observing: fewer than `frames` observations accepted, and fewer than 2 × `frames` offered (so a
  // face where the detector and the tracker keep disagreeing costs at most 2 × frames detector runs).
  bool collecting() const { return count_ < options_.frames && attempts_ < 2 * options_.frames; }
  // The correction is complete and applied: observing has ended with at least half of `frames` accepted.
  bool ready() const { return options_.frames > 0 && !collecting() && 2 * count_ >= options_.frames; }
  int observations() const { return count_; }  // accepted
  int attempts() const { return attempts_; }   // offered while collecting

  // One frame: the detector's and the tracker's landmarks (pixels), the tracked head pose and the camera's
  // focal length. Returns false (and keeps nothing) when no longer collecting, or when the two disagree by
  // more than max_disagreement or a value is not finite (an attempt all the same).
  bool Observe(const Landmarks2D& detected_px, const Landmarks2D& tracked_px, const Eigen::Matrix3d& R_cam_from_model,
               double depth_cm, double focal_length_px);

  // The pixel offsets to add to a frame's landmarks with this pose (zero until ready()).
  Landmarks2D Correction(const Eigen::Matrix3d& R_cam_from_model, double depth_cm, double focal_length_px) const;

  // The mean offset per landmark in the model frame (cm), weight not applied.
  Landmarks3D offsets_in_model_cm() const;

  void Reset();

 private:
  LandmarkCalibrationOptions options_;
  Landmarks3D sum_in_model_cm_ = Landmarks3D::Zero();
  int count_ = 0;
  int attempts_ = 0;
};

}  // namespace gombf
