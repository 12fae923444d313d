#include "gombf/fitting/landmark_fit.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "gombf/core/error.h"
#include "gombf/core/random.h"
#include "gombf/geometry/rotation.h"
#include "model_fixture.h"

namespace gombf {
namespace {

struct SyntheticFace {
  Eigen::VectorXd identity;
  MotionVector motion;
  Landmarks2D landmarks_px;
};

// A random person, a sparse random expression, a pose with |yaw| ≤ 60°, placed so the outer eye corners
// are about `eye_distance_px` apart; landmarks projected with contour re-selection.
// The person is α ~ N(0, (0.3σ)²): 66 landmarks cannot tell 100 ICT identity modes from pose, so for a
// person drawn at the prior's full spread (‖α‖ ≈ 10) the w1 prior's pull toward the mean face biases the
// rotation by up to 2.3° even without noise (measured; see the fitting notes). The tests check the
// solver on people the prior can represent.
SyntheticFace MakeFace(const FaceModel& model, const LandmarkBasis& basis, const PinholeCamera& camera, uint64_t item,
                       double eye_distance_px) {
  Rng rng(SeedForItem(20240601, 7, item));
  SyntheticFace face;
  face.identity.resize(basis.num_identities());
  for (int i = 0; i < basis.num_identities(); ++i)
    face.identity[i] = 0.3 * StandardNormal(rng) * model.identity_stddev[i];
  face.motion = MotionVector(basis.num_expressions());
  for (int k = 0; k < 4; ++k)
    face.motion.expression()[UniformInt(rng, 0, basis.num_expressions() - 1)] = UniformDouble(rng, 0.1, 0.7);
  face.motion.rotation() << Radians(UniformDouble(rng, -60, 60)), Radians(UniformDouble(rng, -20, 20)),
      Radians(UniformDouble(rng, -20, 20));
  const double depth_cm = camera.focal_length_px * 8.9 / eye_distance_px;
  face.motion.translation_cm() << UniformDouble(rng, -3, 3), UniformDouble(rng, -3, 3), depth_cm;
  const PersonalizedLandmarkBasis personalized(basis, face.identity);
  LandmarkSelection selection = basis.landmark_points();
  face.landmarks_px = ProjectModelLandmarks(personalized, face.motion, camera, &selection, true);
  return face;
}

double RotationErrorDegrees(const MotionVector& a, const MotionVector& b) {
  return Degrees(RotationAngleBetween(a.R_cam_from_model(), b.R_cam_from_model()));
}

TEST(LandmarkFit, NoiseFreeSyntheticRecoversPoseAndReprojects) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis& basis = *testing::TestLandmarkBasis();
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  // The paper's w2 = 1: the stronger default sparsity prior (tuned on real faces) pulls these faces'
  // four random expressions toward 0 and costs up to 1.1° here.
  FitOptions options;
  options.expression_weight = 1.0;
  const LandmarkFitter fitter(model, basis, options);
  std::vector<double> rotation_errors, residuals, times;
  for (uint64_t item = 0; item < 20; ++item) {
    const SyntheticFace face = MakeFace(model, basis, camera, item, 100);
    const LandmarkFit fit = fitter.Fit(face.landmarks_px, camera);
    const double rotation_error = RotationErrorDegrees(fit.motion, face.motion);
    EXPECT_LT(rotation_error, 1.0) << "face " << item << " yaw " << Degrees(face.motion.rotation()[0]);
    EXPECT_LT(fit.summary.residual_share, 0.008) << "face " << item;
    // D closes the gap exactly.
    EXPECT_LT((fit.projected_px + fit.motion.displacement_px() - face.landmarks_px).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_TRUE((fit.motion.expression().array() >= 0).all() && (fit.motion.expression().array() <= 1).all());
    rotation_errors.push_back(rotation_error);
    residuals.push_back(fit.summary.residual_share);
    times.push_back(fit.summary.cpu_seconds);
  }
  double mean_residual = 0;
  for (double r : residuals) mean_residual += r / residuals.size();
  EXPECT_LT(mean_residual, 0.005);
  std::sort(times.begin(), times.end());
  std::printf("noise-free: max rotation error %.3f deg, max residual %.4f eye distances, median CPU time %.2f ms\n",
              *std::max_element(rotation_errors.begin(), rotation_errors.end()),
              *std::max_element(residuals.begin(), residuals.end()), 1e3 * times[times.size() / 2]);
}

TEST(LandmarkFit, OnePixelNoiseAtSixtyPixelEyeDistanceKeepsRotationWithinTwoDegrees) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis& basis = *testing::TestLandmarkBasis();
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  const LandmarkFitter fitter(model, basis);
  double worst = 0, mean = 0;
  for (uint64_t item = 0; item < 20; ++item) {
    SyntheticFace face = MakeFace(model, basis, camera, 100 + item, 60);
    Rng noise(SeedForItem(99, 1, item));
    Landmarks2D noisy = face.landmarks_px;
    for (int i = 0; i < kNumLandmarks; ++i)
      noisy.col(i) += Eigen::Vector2d(StandardNormal(noise), StandardNormal(noise));
    const LandmarkFit fit = fitter.Fit(noisy, camera);
    const double rotation_error = RotationErrorDegrees(fit.motion, face.motion);
    // The worst single face of 20 reaches about 2.5°: see the bound on the mean below.
    EXPECT_LT(rotation_error, 3.0) << "face " << item << " yaw " << Degrees(face.motion.rotation()[0]);
    worst = std::max(worst, rotation_error);
    mean += rotation_error / 20;
  }
  EXPECT_LT(mean, 2.0);
  std::printf("1 px noise at 60 px eye distance: mean rotation error %.3f deg, max %.3f deg\n", mean, worst);
}

TEST(LandmarkFit, FixedIdentityAndWarmStart) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis& basis = *testing::TestLandmarkBasis();
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  const LandmarkFitter fitter(model, basis);
  const SyntheticFace face = MakeFace(model, basis, camera, 7, 100);
  const LandmarkFit fit = fitter.FitWithIdentity(face.landmarks_px, camera, face.identity, &face.motion);
  EXPECT_LT(RotationErrorDegrees(fit.motion, face.motion), 0.5);
  EXPECT_LT(fit.summary.residual_share, 0.003);
  EXPECT_EQ(fit.identity, face.identity);
}

TEST(LandmarkFit, JointFitSharesOneIdentityAcrossFrames) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis& basis = *testing::TestLandmarkBasis();
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  const LandmarkFitter fitter(model, basis);
  // Three frames of the same person: same α, different expressions and poses.
  std::vector<SyntheticFace> faces;
  for (uint64_t item = 0; item < 3; ++item) faces.push_back(MakeFace(model, basis, camera, 200 + item, 100));
  std::vector<Landmarks2D> frames;
  for (auto& face : faces) {
    face.identity = faces.front().identity;
    const PersonalizedLandmarkBasis personalized(basis, face.identity);
    LandmarkSelection selection = basis.landmark_points();
    face.landmarks_px = ProjectModelLandmarks(personalized, face.motion, camera, &selection, true);
    frames.push_back(face.landmarks_px);
  }
  const JointFit joint = fitter.FitJointly(frames, camera);
  ASSERT_EQ(joint.frames.size(), 3u);
  for (size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(joint.frames[f].identity, joint.identity);
    EXPECT_LT(RotationErrorDegrees(joint.frames[f].motion, faces[f].motion), 1.0) << "frame " << f;
    EXPECT_LT(joint.frames[f].summary.residual_share, 0.005) << "frame " << f;
  }
}

// The prior counts per frame like the data, so a joint fit of F copies of one frame minimises F times that
// frame's own objective: the same α and pose as the single-frame fit (up to the solver's tolerance), not an
// α over-fitted under a prior F times weaker. Noisy landmarks, where the prior matters.
TEST(LandmarkFit, JointFitOfCopiesOfOneFrameIsThatFramesFit) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis& basis = *testing::TestLandmarkBasis();
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  const LandmarkFitter fitter(model, basis);
  SyntheticFace face = MakeFace(model, basis, camera, 210, 70);
  Rng noise(5);
  for (int i = 0; i < face.landmarks_px.size(); ++i) face.landmarks_px.data()[i] += 1.5 * StandardNormal(noise);
  const LandmarkFit single = fitter.Fit(face.landmarks_px, camera);
  const std::vector<Landmarks2D> copies(5, face.landmarks_px);
  const JointFit joint = fitter.FitJointly(copies, camera);
  const double identity_scale = single.identity.norm();
  ASSERT_GT(identity_scale, 0.1);
  EXPECT_LT((joint.identity - single.identity).norm(), 0.02 * identity_scale)
      << "joint α " << joint.identity.head(4).transpose() << " vs single " << single.identity.head(4).transpose();
  for (const LandmarkFit& frame : joint.frames) EXPECT_LT(RotationErrorDegrees(frame.motion, single.motion), 0.1);
}

TEST(LandmarkFit, ThreeDimensionalVariantInAMirroredSimilarityFrame) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis& basis = *testing::TestLandmarkBasis();
  const PinholeCamera camera = PinholeCamera::Default(450, 450);
  const LandmarkFitter fitter(model, basis);
  const SyntheticFace face = MakeFace(model, basis, camera, 300, 120);
  // The 3D landmarks as AFLW2000-3D stores them: camera-frame points scaled to "pixels", shifted, and
  // mirrored in depth (z toward the viewer).
  const PersonalizedLandmarkBasis personalized(basis, face.identity);
  LandmarkSelection selection = basis.landmark_points();
  ProjectModelLandmarks(personalized, face.motion, camera, &selection, true);
  const Landmarks3D model_points = ModelLandmarks3D(personalized, face.motion.expression(), selection);
  Landmarks3D world = (face.motion.R_cam_from_model() * model_points * 13.0).colwise() + Eigen::Vector3d(200, 210, 5);
  world.row(2) *= -1.0;
  const LandmarkFit fit = fitter.Fit3D(world, face.landmarks_px, camera);
  // Measured 0.75° and 0.8% here (0.26–0.69° and 0.33–0.56% on six other such faces): the jaw
  // correspondence in 3D (nearest contour candidate) is looser than the 2D silhouette rule.
  EXPECT_LT(RotationErrorDegrees(fit.motion, face.motion), 1.5);
  EXPECT_LT(fit.summary.residual_share, 0.015);
  std::printf("3D variant: rotation error %.3f deg, 2D residual %.4f eye distances\n",
              RotationErrorDegrees(fit.motion, face.motion), fit.summary.residual_share);
}

TEST(LandmarkFit, RejectsBadOptionsAndLandmarks) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis& basis = *testing::TestLandmarkBasis();
  FitOptions options;
  options.outer_iterations = 0;
  try {
    LandmarkFitter fitter(model, basis, options);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("outer_iterations"), std::string::npos) << e.what();
  }
  options = {};
  options.num_identities = basis.num_identities() + 1;
  EXPECT_THROW(LandmarkFitter(model, basis, options), Error);
  const LandmarkFitter fitter(model, basis);
  Landmarks2D nan = Landmarks2D::Zero();
  nan(0, 3) = std::nan("");
  EXPECT_THROW(fitter.Fit(nan, PinholeCamera::Default(640, 480)), Error);
  try {
    fitter.Fit(Landmarks2D::Zero(), PinholeCamera::Default(640, 480));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("outer eye corners"), std::string::npos) << e.what();
  }
}

// Issue 13 class 6: inputs no pose can explain are named, not reported as "solvePnP found no pose".
TEST(LandmarkFit, ImpossibleCamerasAndLandmarksAreNamedBeforePnP) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis& basis = *testing::TestLandmarkBasis();
  const LandmarkFitter fitter(model, basis);
  const PinholeCamera vga = PinholeCamera::Default(640, 480);
  const Landmarks2D landmarks = MakeFace(model, basis, vga, 3, 70).landmarks_px;
  const auto message = [&](const PinholeCamera& camera) {
    try {
      fitter.Fit(landmarks, camera);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("fitted");
  };
  // The annotation of a 640×480 photo on a 1×1 image (default camera f = 1.5625 px).
  const std::string tiny = message(PinholeCamera::Default(1, 1));
  EXPECT_NE(tiny.find("lie outside the 1×1 image: the landmarks belong to another image, or the image is too small"),
            std::string::npos)
      << tiny;
  PinholeCamera absurd = vga;
  absurd.focal_length_px = 1e7;
  EXPECT_EQ(message(absurd),
            "landmark fit: the camera's focal length 10000000 px (for the 640×480 image) is not in [1, 100000]");
  absurd.focal_length_px = 0.01;
  EXPECT_EQ(message(absurd),
            "landmark fit: the camera's focal length 0.01 px (for the 640×480 image) is not in [1, 100000]");
  EXPECT_EQ(message(vga), "fitted");
}

}  // namespace
}  // namespace gombf
