// Fitting the parametric face to landmarks: the paper's Eq. 10 (IV.C.2) and its 300W-3D variant (V.A.1).
//
//   E(α, δ, R, t) = s² Σ_k ‖Π_Q(R·(B_id α + B_exp δ)^(l_k) + t) − p_k‖²  +  w1 Σ_i (α_i/σ_i)²  +  w2 Σ_j δ_j
//
// minimised by coordinate descent: {R, t} by cv::solvePnP (the modern POSIT: EPnP or the previous pose,
// refined by Levenberg–Marquardt), then {α, δ} by L-BFGS-B (δ ∈ [0, 1], where the L1 term is linear;
// α boxed to ±identity_bound σ), then the contour landmarks {l_k} re-selected for the new pose.
// The focal length is fixed (the camera is given). Finally D = p − projected landmarks.
//
// Units of the landmark term: pixels, but of the face rescaled so that its outer-eye distance is
// `reference_eye_distance_px` (s = reference / measured eye distance). With the default 100 px this is
// exactly the paper's pixel energy for a face with 100 px between the outer eye corners (a 300-W / HELEN
// crop), and the balance between w1, w2 and the data term does not change with image resolution.
// Set reference_eye_distance_px = 0 for raw image pixels (s = 1), literally Eq. 10.
//
// Every solve works on the landmark sub-basis (model/landmark_basis.h), never on the full mesh.
// LandmarkFitter is immutable after construction: its Fit* methods are thread-safe.
#pragma once

#include <Eigen/Core>

#include <span>
#include <vector>

#include "gombf/core/landmarks.h"
#include "gombf/geometry/camera.h"
#include "gombf/geometry/motion_vector.h"
#include "gombf/model/face_model.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/projection/face_projection.h"

namespace gombf {

struct FitOptions {
  int outer_iterations = 3;       // coordinate-descent rounds (pose, contour, shape); the paper's 3
  double identity_weight = 10.0;  // w1, on Σ (α_i/σ_i)²
  // w2, on Σ |δ_j| = Σ δ_j. The paper's 1 is far too weak in these units with the ICT blendshapes: on
  // HELEN it drives 9 of 53 expressions to saturation per face (cheekPuff, eyeLookIn, noseSneer at ≈1)
  // for a residual gain of 0.2% of the eye distance; 50 keeps δ sparse (≈0.8 saturated per face) at a
  // mean residual of 2.8% (see the fitting notes for the sweep).
  double expression_weight = 50.0;
  double reference_eye_distance_px = 100.0;     // scale of the landmark term (see above); 0: image pixels
  LandmarkSubset subset = LandmarkSubset::k66;  // the paper fits 66 points (no inner mouth corners)
  int num_identities = -1;                      // fit the first N identity modes; −1: all of the model's
  double identity_bound = 4.0;                  // |α_i| ≤ bound·σ_i (a plausible face); 0: unbounded
  bool reselect_contour = true;                 // jaw-line re-selection after each round ([34])
  // Let L-BFGS-B also move the pose (a rotation increment and a translation per frame) while it
  // solves α, δ; solvePnP still sets the pose at the start of every round. Plain alternation
  // (false: the paper's literal scheme) converges slowly along the pose–shape valley: on synthetic
  // faces with known answers it leaves 1.5–10° rotation errors after 3 rounds (see the notes).
  bool refine_pose_jointly = true;
  int max_solver_iterations = 100;  // L-BFGS-B iterations per shape solve
  double solver_tolerance = 0.01;   // L-BFGS-B: projected-gradient infinity norm, preconditioned variables

  // Fails naming the field and the reason.
  void Validate(const LandmarkBasis& basis) const;
};

struct FitSummary {
  int outer_iterations = 0;
  int solver_iterations = 0;   // L-BFGS-B iterations summed over all rounds
  double energy = 0;           // E at the end (landmark term + priors)
  double landmark_energy = 0;  // the landmark term alone (scaled units, see above)
  double residual_px = 0;      // mean point distance over the subset, before D, image pixels
  double residual_share = 0;   // residual_px / outer-eye distance of the target landmarks
  double seconds = 0;          // wall time of the fit
  double cpu_seconds = 0;      // CPU time of the fitting thread (the cost on one core, free of contention)
};

// One fitted face: identity α, motion P = [δ; θ; t; D], the camera, the contour selection used.
struct LandmarkFit {
  Eigen::VectorXd identity;  // α (the model's full length; modes beyond num_identities are 0)
  MotionVector motion;       // δ, θ, t (cm) and D (px) = target − projected_px
  PinholeCamera camera;
  LandmarkSelection selection{};                   // sub-basis point of each landmark at the fitted pose
  Landmarks2D projected_px = Landmarks2D::Zero();  // model landmarks before D
  FitSummary summary;
};

// One identity for several frames of the same person.
struct JointFit {
  Eigen::VectorXd identity;
  std::vector<LandmarkFit> frames;  // each with the shared identity
  FitSummary summary;               // over all frames (residuals are means over frames)
};

class LandmarkFitter {
 public:
  // σ_i from `identity_stddev` (size = the basis's identities).
  LandmarkFitter(const LandmarkBasis& basis, const Eigen::VectorXd& identity_stddev, FitOptions options = {});
  // σ_i from the model.
  LandmarkFitter(const FaceModel& model, const LandmarkBasis& basis, FitOptions options = {});

  const FitOptions& options() const { return options_; }
  const LandmarkBasis& basis() const { return *basis_; }

  // Fits α, δ, θ, t to 68 image landmarks (pixels). `initial` (optional) seeds δ and the pose, e.g.
  // the previous frame's; otherwise the pose starts from EPnP on the neutral mean face.
  LandmarkFit Fit(const Landmarks2D& landmarks_px, const PinholeCamera& camera,
                  const MotionVector* initial = nullptr) const;
  // Same with α fixed (a known person): fits δ, θ, t only.
  LandmarkFit FitWithIdentity(const Landmarks2D& landmarks_px, const PinholeCamera& camera,
                              const Eigen::VectorXd& identity, const MotionVector* initial = nullptr) const;
  // One α shared by all frames, δ, θ, t per frame. The identity prior is weighted by the number of frames
  // (as if each frame brought its own), so F copies of one frame give that frame's own fit.
  JointFit FitJointly(std::span<const Landmarks2D> frames_px, const PinholeCamera& camera) const;
  // The 300W-3D processing: α, δ fitted to 3D landmarks (any similarity frame: world space of the
  // data set, any scale and units), then θ, t by PnP against the 2D landmarks and D from them. The 3D
  // frame must be camera-like (x right, y down, z away from the viewer) up to a similarity; a frame that
  // is its mirror image in depth (AFLW2000-3D's pt3d_68: image x, y and z toward the viewer) is detected
  // by the alignment residual and un-mirrored. summary.landmark_energy reports the 3D term; residual_*
  // are those of the final 2D reprojection.
  LandmarkFit Fit3D(const Landmarks3D& landmarks_world, const Landmarks2D& landmarks_px,
                    const PinholeCamera& camera) const;

 private:
  const LandmarkBasis* basis_;
  Eigen::VectorXd identity_stddev_;
  FitOptions options_;
  int num_identities_ = 0;
};

}  // namespace gombf
