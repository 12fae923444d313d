// Scene parameters from text (command-line options) and the standard framing of a face in a camera.
#pragma once

#include <Eigen/Core>

#include <string>

#include "gombf/geometry/camera.h"
#include "gombf/geometry/rotation.h"
#include "gombf/model/face_model.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/projection/face_projection.h"
#include "gombf/render/shading.h"

namespace gombf {

// "0:1.5,3:-1" → α with α_0 = 1.5, α_3 = −1, the rest 0 (length: the model's identity count). Empty → zeros.
Eigen::VectorXf ParseIdentitySpec(const std::string& text, const FaceModel& model);
// "jawOpen=0.8,eyeBlink_L=1" → δ by ARKit name. Unknown names fail with the list of valid names;
// weights must lie in [0, 1].
Eigen::VectorXf ParseExpressionSpec(const std::string& text, const FaceModel& model);
// "phong" (frontal-ish default light), "phong:X,Y,Z" (direction toward the light, camera frame, any
// length), "sh:FILE" (SH from an equirectangular environment image), "unlit".
Lighting ParseLightSpec(const std::string& text);
// "x,y,z" → vector; fails naming `what`.
Eigen::Vector3d ParseVector3(const std::string& text, const std::string& what);

// The face's reference point in the model frame: the mean of the 68 neutral landmark vertices.
Eigen::Vector3d FaceCentreInModel(const FaceModel& model);
// Width of the neutral face: the x extent of the 17 jaw-line landmark vertices, cm.
double FaceWidthCm(const FaceModel& model);
// Translation that puts the face centre at `distance_cm` on the optical axis for rotation R.
Eigen::Vector3d TranslationForDistance(const FaceModel& model, const Eigen::Matrix3d& R_cam_from_model,
                                       double distance_cm);
// Distance at which the neutral face area spans `fraction` of the image width.
double DistanceForFaceSpan(const FaceModel& model, const PinholeCamera& camera, double fraction);

// The exact 68 image landmarks of a face (paper Eq. 2, D = 0) with the contour re-selected for the pose;
// the chosen sub-basis points are written to `selection` when it is given.
Landmarks2D ExactLandmarks(const LandmarkBasis& basis, const Eigen::VectorXd& identity,
                           const Eigen::VectorXd& expression, const EulerAngles& rotation,
                           const Eigen::Vector3d& translation_cm, const PinholeCamera& camera,
                           LandmarkSelection* selection = nullptr);

}  // namespace gombf
