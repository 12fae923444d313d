#include "gombf/render/scene_spec.h"

#include <opencv2/imgcodecs.hpp>

#include <charconv>
#include <cmath>
#include <sstream>
#include <vector>

#include "gombf/core/error.h"
#include "gombf/render/face_renderer.h"

namespace gombf {

namespace {

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string current;
  std::istringstream stream(text);
  while (std::getline(stream, current, separator)) {
    const auto first = current.find_first_not_of(" \t");
    const auto last = current.find_last_not_of(" \t");
    if (first != std::string::npos) parts.push_back(current.substr(first, last - first + 1));
  }
  return parts;
}

double ParseNumber(const std::string& text, const std::string& what) {
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  GOMBF_CHECK(error == std::errc() && end == text.data() + text.size() && std::isfinite(value),
              "{}: '{}' is not a number", what, text);
  return value;
}

}  // namespace

Eigen::VectorXf ParseIdentitySpec(const std::string& text, const FaceModel& model) {
  Eigen::VectorXf identity = Eigen::VectorXf::Zero(model.num_identities());
  for (const std::string& item : Split(text, ',')) {
    const auto colon = item.find(':');
    GOMBF_CHECK(colon != std::string::npos, "--identity: '{}' is not INDEX:VALUE", item);
    const double index = ParseNumber(item.substr(0, colon), "--identity index");
    GOMBF_CHECK(index >= 0 && index < model.num_identities() && index == std::floor(index),
                "--identity: index {} outside [0, {})", item.substr(0, colon), model.num_identities());
    identity[static_cast<int>(index)] = static_cast<float>(ParseNumber(item.substr(colon + 1), "--identity value"));
  }
  return identity;
}

Eigen::VectorXf ParseExpressionSpec(const std::string& text, const FaceModel& model) {
  Eigen::VectorXf expression = Eigen::VectorXf::Zero(model.num_expressions());
  for (const std::string& item : Split(text, ',')) {
    const auto equals = item.find('=');
    GOMBF_CHECK(equals != std::string::npos, "--expression: '{}' is not NAME=WEIGHT", item);
    const std::string name = item.substr(0, equals);
    const int index = model.ExpressionIndex(name);
    if (index < 0) {
      std::string valid;
      for (const auto& known : model.expression_names) valid += (valid.empty() ? "" : ", ") + known;
      Fail("--expression: unknown expression '{}'; valid names: {}", name, valid);
    }
    const double weight = ParseNumber(item.substr(equals + 1), "--expression weight of " + name);
    GOMBF_CHECK(weight >= 0 && weight <= 1, "--expression: weight {} of {} outside [0, 1]", weight, name);
    expression[index] = static_cast<float>(weight);
  }
  return expression;
}

Eigen::Vector3d ParseVector3(const std::string& text, const std::string& what) {
  const std::vector<std::string> parts = Split(text, ',');
  GOMBF_CHECK(parts.size() == 3, "{}: '{}' must be three comma-separated numbers", what, text);
  return {ParseNumber(parts[0], what), ParseNumber(parts[1], what), ParseNumber(parts[2], what)};
}

Lighting ParseLightSpec(const std::string& text) {
  if (text == "unlit") return Lighting::Unlit();
  if (text == "phong" || text.empty()) {
    PhongLight light;
    light.direction_to_light = Eigen::Vector3f(0.35f, -0.45f, -1.0f).normalized();  // above-left of the camera
    return Lighting::Phong(light);
  }
  if (text.rfind("phong:", 0) == 0) {
    const Eigen::Vector3d direction = ParseVector3(text.substr(6), "--light phong direction");
    GOMBF_CHECK(direction.norm() > 0, "--light: the Phong direction must not be zero");
    PhongLight light;
    light.direction_to_light = direction.normalized().cast<float>();
    return Lighting::Phong(light);
  }
  if (text.rfind("sh:", 0) == 0) {
    const std::string file = text.substr(3);
    const cv::Mat image = cv::imread(file, cv::IMREAD_ANYCOLOR | cv::IMREAD_ANYDEPTH);
    GOMBF_CHECK(!image.empty(), "--light: cannot read environment image '{}'", file);
    SphericalHarmonicsLight light = ProjectEnvironmentToSh(image, 1.0f, file);
    // Normalise the exposure: the mean irradiance over the front hemisphere of a face becomes ~π·0.9.
    const float front = light.Irradiance({0, 0, -1}).mean();
    if (front > 0) light.radiance *= 0.9f * 3.14159265f / front;
    return Lighting::Sh(light);
  }
  Fail("--light: '{}' is not one of phong, phong:X,Y,Z, sh:FILE, unlit", text);
}

Eigen::Vector3d FaceCentreInModel(const FaceModel& model) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const int v : model.landmark_vertex_ids) sum += model.neutral_vertices.col(v).cast<double>();
  return sum / kNumLandmarks;
}

double FaceWidthCm(const FaceModel& model) {
  float low = std::numeric_limits<float>::infinity(), high = -low;
  for (int i = 0; i < kNumJawLandmarks; ++i) {
    low = std::min(low, model.neutral_vertices(0, model.landmark_vertex_ids[i]));
    high = std::max(high, model.neutral_vertices(0, model.landmark_vertex_ids[i]));
  }
  GOMBF_CHECK(high > low, "face model: the jaw landmarks have no width");
  return high - low;
}

Eigen::Vector3d TranslationForDistance(const FaceModel& model, const Eigen::Matrix3d& R_cam_from_model,
                                       double distance_cm) {
  GOMBF_CHECK(std::isfinite(distance_cm) && distance_cm > 0, "distance {} cm must be positive", distance_cm);
  return Eigen::Vector3d(0, 0, distance_cm) - R_cam_from_model * FaceCentreInModel(model);
}

double DistanceForFaceSpan(const FaceModel& model, const PinholeCamera& camera, double fraction) {
  GOMBF_CHECK(fraction > 0 && fraction < 10, "face span fraction {} must be positive", fraction);
  return camera.focal_length_px * FaceWidthCm(model) / (fraction * camera.width);
}

Landmarks2D ExactLandmarks(const LandmarkBasis& basis, const Eigen::VectorXd& identity,
                           const Eigen::VectorXd& expression, const EulerAngles& rotation,
                           const Eigen::Vector3d& translation_cm, const PinholeCamera& camera,
                           LandmarkSelection* selection) {
  GOMBF_CHECK(expression.size() == basis.num_expressions(), "landmarks: {} expression weights, the model has {}",
              expression.size(), basis.num_expressions());
  Eigen::VectorXd full_identity = Eigen::VectorXd::Zero(basis.num_identities());
  GOMBF_CHECK(identity.size() <= basis.num_identities(), "landmarks: {} identity coefficients, the model has {}",
              identity.size(), basis.num_identities());
  full_identity.head(identity.size()) = identity;
  const PersonalizedLandmarkBasis personal(basis, full_identity);
  MotionVector motion(basis.num_expressions());
  motion.expression() = expression;
  motion.rotation() = rotation.AsVector();
  motion.translation_cm() = translation_cm;
  LandmarkSelection chosen = basis.landmark_points();
  const Landmarks2D landmarks = ProjectModelLandmarks(personal, motion, camera, &chosen, true);
  if (selection) *selection = chosen;
  return landmarks;
}

}  // namespace gombf
