#include "gombf/projection/contour.h"

#include <gtest/gtest.h>

#include "gombf/core/random.h"
#include "gombf/geometry/rotation.h"
#include "gombf/projection/face_projection.h"
#include "model_fixture.h"

namespace gombf {
namespace {

struct PosedFace {
  MotionVector motion;
  LandmarkSelection selection{};
  Landmarks2D landmarks;
};

PosedFace Pose(const PersonalizedLandmarkBasis& basis, const PinholeCamera& camera, double yaw_deg, double pitch_deg,
               double roll_deg, double distance_cm = 60.0) {
  PosedFace posed{MotionVector(basis.basis().num_expressions())};
  posed.motion.rotation() = Eigen::Vector3d(Radians(yaw_deg), Radians(pitch_deg), Radians(roll_deg));
  posed.motion.translation_cm() = Eigen::Vector3d(0, 0, distance_cm);
  posed.landmarks = ProjectModelLandmarks(basis, posed.motion, camera, &posed.selection, /*reselect_contour=*/true);
  return posed;
}

// The side (+1: model +x, −1: model −x) that turns away from the camera: the one the nose points to.
int FarSide(const Eigen::Matrix3d& R_cam_from_model) {
  const Eigen::Vector2d x_axis = R_cam_from_model.col(0).head<2>();
  const Eigen::Vector2d nose_direction = R_cam_from_model.col(2).head<2>();
  return x_axis.dot(nose_direction) > 0 ? 1 : -1;
}

class ContourTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = testing::TestFaceModel();
    if (!model_) GTEST_SKIP() << testing::TestFaceModelUnavailableReason();
    basis_ = PersonalizedLandmarkBasis(*testing::TestLandmarkBasis(), Eigen::VectorXd::Zero(model_->num_identities()));
    for (const auto& part : model_->parts)
      if (part.name == "Face") face_ = part;
  }

  // How far (px, along the face's horizontal image axis) the projected face-area mesh reaches beyond
  // each selected far-side jaw point, among mesh vertices within 1 px of its height. ≤ 0 means the
  // point is on the silhouette.
  std::vector<double> SilhouetteExcess(const PosedFace& posed, const PinholeCamera& camera, int far_side,
                                       const Eigen::VectorXd& identity = Eigen::VectorXd()) const {
    const Eigen::Matrix3d R = posed.motion.R_cam_from_model();
    const Eigen::Vector3d t = posed.motion.translation_cm();
    const Eigen::Matrix3Xf mesh = model_->Vertices(identity.cast<float>(), Eigen::VectorXf());
    Eigen::Vector2d axis = R.col(0).head<2>().normalized();
    const Eigen::Vector2d up(-axis.y(), axis.x());
    std::vector<Eigen::Vector2d> pixels;
    for (int v = face_.first_vertex; v < face_.first_vertex + face_.vertex_count; ++v)
      pixels.push_back(camera.Project(Eigen::Vector3d(R * mesh.col(v).cast<double>() + t)));
    std::vector<double> excess;
    const auto& sides = basis_.basis().landmark_side();
    for (int j = 0; j < kNumJawLandmarks; ++j) {
      if (sides[j] != far_side) continue;
      const Eigen::Vector2d selected = posed.landmarks.col(j);
      double reach = -1e9;
      for (const auto& pixel : pixels)
        if (std::abs(up.dot(pixel - selected)) < 1.0) reach = std::max(reach, far_side * axis.dot(pixel - selected));
      excess.push_back(reach);
    }
    return excess;
  }

  const FaceModel* model_ = nullptr;
  PersonalizedLandmarkBasis basis_;
  MeshPart face_;
};

TEST_F(ContourTest, FrontalPoseKeepsTheFrontalJawVertices) {
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  // (Much closer than 60 cm, perspective genuinely moves the silhouette of the upper jaw outward.)
  for (double distance : {60.0, 120.0}) {
    const PosedFace posed = Pose(basis_, camera, 0, 0, 0, distance);
    EXPECT_EQ(posed.selection, basis_.basis().landmark_points()) << "at " << distance << " cm";
  }
  // Small rotations in pitch and roll do not slide the contour either.
  const PosedFace tilted = Pose(basis_, camera, 0, 10, 15);
  EXPECT_EQ(tilted.selection, basis_.basis().landmark_points());
}

TEST_F(ContourTest, TurnedFaceSlidesTheFarSideOntoTheSilhouette) {
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  for (double yaw : {40.0, -40.0}) {
    for (double roll : {0.0, 20.0}) {
      const PosedFace posed = Pose(basis_, camera, yaw, 0, roll);
      const int far_side = FarSide(posed.motion.R_cam_from_model());
      EXPECT_EQ(far_side, yaw > 0 ? 1 : -1);  // positive yaw turns the nose toward the image's right
      const auto& sides = basis_.basis().landmark_side();
      const auto& frontal = basis_.basis().landmark_points();
      int slid = 0;
      for (int j = 0; j < kNumJawLandmarks; ++j) {
        if (sides[j] == far_side && posed.selection[j] != frontal[j]) ++slid;
        // The near side's silhouette lies beyond the frontal vertex (toward the ear): it stays.
        if (sides[j] == -far_side) EXPECT_EQ(posed.selection[j], frontal[j]) << "yaw " << yaw << " landmark " << j + 1;
      }
      EXPECT_EQ(posed.selection[kChin], frontal[kChin]);
      EXPECT_GE(slid, 6) << "yaw " << yaw << " roll " << roll;
      // Non-jaw landmarks never move.
      for (int i = kNumJawLandmarks; i < kNumLandmarks; ++i) EXPECT_EQ(posed.selection[i], frontal[i]);
      const std::vector<double> excess = SilhouetteExcess(posed, camera, far_side);
      for (size_t k = 0; k < excess.size(); ++k)
        EXPECT_LT(excess[k], 1.5) << "yaw " << yaw << " roll " << roll << " far-side jaw point " << k;
      std::printf("yaw %+.0f roll %.0f: %d far-side points slid; silhouette excess max %.2f px\n", yaw, roll, slid,
                  *std::max_element(excess.begin(), excess.end()));
    }
  }
}

TEST_F(ContourTest, SilhouetteHoldsForOtherIdentitiesAndYaws) {
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  Rng rng(SeedForItem(3, 0));
  // Random identities move the jaw by millimetres off the neutral lines' planes: the lines still hold
  // the silhouette to within a mesh spacing (3 px ≈ 1.8 mm at 60 cm).
  for (int person = 0; person < 4; ++person) {
    Eigen::VectorXd identity(model_->num_identities());
    for (auto& a : identity) a = StandardNormal(rng);
    const PersonalizedLandmarkBasis personal(*testing::TestLandmarkBasis(), identity);
    // Up to ~40°: beyond that the nose and the lips start to break the cheek's outline (at 50° the
    // nose tip reaches 5-17 px past the cheek at nose height), which the jaw contour does not follow.
    for (double yaw : {30.0, -35.0, 40.0, -40.0}) {
      const PosedFace posed = Pose(personal, camera, yaw, 5, 0);
      const int far_side = FarSide(posed.motion.R_cam_from_model());
      const std::vector<double> excess = SilhouetteExcess(posed, camera, far_side, identity);
      for (size_t k = 0; k < excess.size(); ++k)
        EXPECT_LT(excess[k], 3.0) << "person " << person << " yaw " << yaw << " far-side jaw point " << k;
    }
  }
}

TEST_F(ContourTest, WithoutReselectionTheGivenSelectionIsUsed) {
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  const PosedFace turned = Pose(basis_, camera, 40, 0, 0);
  LandmarkSelection kept = basis_.basis().landmark_points();
  const Landmarks2D fixed = ProjectModelLandmarks(basis_, turned.motion, camera, &kept, /*reselect_contour=*/false);
  EXPECT_EQ(kept, basis_.basis().landmark_points());
  const Landmarks2D frontal_ids = ProjectModelLandmarks(basis_, turned.motion, camera);
  EXPECT_LT((fixed - frontal_ids).norm(), 1e-9);
  EXPECT_GT((fixed - turned.landmarks).norm(), 5.0);  // re-selection moved the far-side jaw
}

}  // namespace
}  // namespace gombf
