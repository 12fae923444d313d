// The priors synthetic faces are drawn from: head pose, expression, distance, Phong and SH lighting,
// and backgrounds. All take an Rng seeded per item (core/random.h), so results do not depend on threads.
//
// Documented prior (used when no labelled pose set is given):
//   yaw ~ U(−60°, 60°), pitch ~ U(−30°, 30°), roll ~ U(−20°, 20°) (each a truncated mixture favouring
//   small angles: with probability 0.5 the range is halved);
//   expression: with probability 0.25 neutral, else 1–4 "actions" (a blendshape, or a symmetric L/R pair
//   together), weights ~ U(0.2, 1);
//   distance: the face (jaw-landmark width) spans U(0.30, 0.60) of the image width;
//   face centre offset from the optical axis: up to ±8% of the image size.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "gombf/core/random.h"
#include "gombf/geometry/camera.h"
#include "gombf/geometry/rotation.h"
#include "gombf/model/face_model.h"
#include "gombf/render/shading.h"

namespace gombf {

struct PosePrior {
  double max_yaw_degrees = 60, max_pitch_degrees = 30, max_roll_degrees = 20;
  double min_face_span = 0.30, max_face_span = 0.60;  // of the image width
  double max_centre_offset = 0.08;                    // of the image size
};

EulerAngles SamplePose(Rng& rng, const PosePrior& prior = {});
// Sparse expression weights in [0, 1] (see the file comment).
Eigen::VectorXf SampleExpression(Rng& rng, const FaceModel& model, double neutral_probability = 0.25);
// Translation (camera frame, cm) for rotation R: the face spans a random fraction of the image and sits
// near the image centre.
Eigen::Vector3d SampleTranslation(Rng& rng, const FaceModel& model, const Eigen::Matrix3d& R_cam_from_model,
                                  const PinholeCamera& camera, const PosePrior& prior = {});

// The 72 Phong illumination settings of SynData1 (deterministic for a seed): directions on a grid of
// 6 azimuths × 3 elevations toward the camera side, each with 4 material/intensity variants (ambient,
// diffuse, specular, shininess, slightly warm or cool light).
std::vector<PhongLight> PhongLightTable(uint64_t seed);

// A random SH environment (when no environment image is given): an ambient sky/ground gradient plus
// one or two directional lights of random colour temperature, exposure-normalised.
SphericalHarmonicsLight SampleShLighting(Rng& rng);
// SH from an environment image, randomly rotated about the vertical axis and exposure-normalised.
SphericalHarmonicsLight ShFromEnvironment(Rng& rng, const cv::Mat& environment, const std::string& name);
// Scales the SH so that a frontal normal's irradiance is π·`level` (mean over channels).
void NormaliseShExposure(SphericalHarmonicsLight& light, float level);

// Gaussian-noise background (SynData1): a random mean colour, per-pixel N(0, σ) noise, lightly blurred.
cv::Mat NoiseBackground(Rng& rng, int width, int height);
// A procedural "room" background: smooth colour gradients and blurred multi-scale noise (used by ibl
// when no photo folder is given).
cv::Mat ProceduralBackground(Rng& rng, int width, int height);
// A random crop (scale 30–100% of the shorter side, random position, random flip) of `photo`, resized.
cv::Mat RandomCrop(Rng& rng, const cv::Mat& photo, int width, int height);

// Image files (jpg/png/bmp) directly in `folder`, sorted; fails when there are none.
std::vector<std::filesystem::path> ListImages(const std::filesystem::path& folder, const std::string& what);

}  // namespace gombf
