#include "gombf/render/shading.h"

#include <gtest/gtest.h>

#include <cmath>

#include "gombf/core/error.h"
#include "gombf/render/scene_spec.h"
#include "model_fixture.h"

namespace gombf {
namespace {

constexpr float kPi = 3.14159265f;

TEST(SphericalHarmonics, ConstantEnvironmentGivesUniformIrradiance) {
  // L = 0.5 everywhere (linear float image): E(n) = π·L for every normal.
  const cv::Mat environment(64, 128, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5));
  const SphericalHarmonicsLight light = ProjectEnvironmentToSh(environment);
  for (const Eigen::Vector3f n : {Eigen::Vector3f(0, 0, -1), Eigen::Vector3f(1, 0, 0), Eigen::Vector3f(0, -1, 0),
                                  Eigen::Vector3f(0.6f, 0.0f, 0.8f)}) {
    const Eigen::Vector3f irradiance = light.Irradiance(n);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(irradiance[c], kPi * 0.5f, 0.01f) << n.transpose();
  }
  // Lambertian shading with that light reproduces half the albedo.
  const Lighting lighting = Lighting::Sh(light);
  const Eigen::Vector3f shaded = lighting.Shade({0.8f, 0.4f, 0.2f}, {0, 0, -1}, {0, 0, -1});
  EXPECT_NEAR(shaded.x(), 0.4f, 0.01f);
  EXPECT_NEAR(shaded.z(), 0.1f, 0.01f);
  // Uniform() is the analytic version of the same.
  EXPECT_NEAR(SphericalHarmonicsLight::Uniform({0.5f, 0.5f, 0.5f}).Irradiance({0, 1, 0}).x(), kPi * 0.5f, 1e-4f);
}

TEST(SphericalHarmonics, BrightUpperHalfLightsUpwardNormals) {
  // The top half of the panorama is "up" (camera −y): normals pointing up get more light than down.
  cv::Mat environment(64, 128, CV_32FC3, cv::Scalar::all(0.05));
  environment.rowRange(0, 32).setTo(cv::Scalar::all(1.0));
  const SphericalHarmonicsLight light = ProjectEnvironmentToSh(environment);
  EXPECT_GT(light.Irradiance({0, -1, 0}).x(), 5 * light.Irradiance({0, 1, 0}).x());
  EXPECT_LT(light.DominantDirection().y(), -0.9f);
  // The panorama's centre column looks toward the camera (−z).
  EXPECT_NEAR(EquirectangularDirection(63.5, 31.5, 128, 64).z(), -1.0f, 1e-3f);
}

TEST(Phong, KnownAnswers) {
  PhongLight light;
  light.direction_to_light = {0, 0, -1};
  light.ambient = 0.2f;
  light.diffuse = 0.6f;
  light.specular = 0.5f;
  light.shininess = 10;
  const Lighting lighting = Lighting::Phong(light);
  // Facing the light and the viewer: ambient + diffuse + full specular.
  const Eigen::Vector3f facing = lighting.Shade({0.5f, 0.5f, 0.5f}, {0, 0, -1}, {0, 0, -1});
  EXPECT_NEAR(facing.x(), 0.2f * 0.5f + 0.6f * 0.5f + 0.5f, 1e-5f);
  // Facing away: ambient only.
  const Eigen::Vector3f away = lighting.Shade({0.5f, 0.5f, 0.5f}, {0, 0, 1}, {0, 0, -1});
  EXPECT_NEAR(away.x(), 0.1f, 1e-5f);
  light.direction_to_light = {0, 0, 2};
  EXPECT_THROW(light.Validate(), Error);
}

TEST(Srgb, RoundTripsEveryByte) {
  for (int i = 0; i < 256; ++i) EXPECT_EQ(SrgbByteFromLinear(LinearFromSrgbByte(uint8_t(i))), i);
}

TEST(SceneSpec, ParsesAndRejects) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const Eigen::VectorXf expression = ParseExpressionSpec("jawOpen=0.8, eyeBlink_L=1", model);
  EXPECT_FLOAT_EQ(expression[model.ExpressionIndex("jawOpen")], 0.8f);
  EXPECT_FLOAT_EQ(expression[model.ExpressionIndex("eyeBlink_L")], 1.0f);
  EXPECT_EQ((expression.array() != 0).count(), 2);
  try {
    ParseExpressionSpec("jawOpn=0.5", model);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("unknown expression 'jawOpn'"), std::string::npos) << message;
    EXPECT_NE(message.find("jawOpen"), std::string::npos) << message;  // lists the valid names
  }
  EXPECT_THROW(ParseExpressionSpec("jawOpen=1.5", model), Error);
  const Eigen::VectorXf identity = ParseIdentitySpec("0:1.5,3:-1", model);
  EXPECT_FLOAT_EQ(identity[0], 1.5f);
  EXPECT_FLOAT_EQ(identity[3], -1.0f);
  EXPECT_THROW(ParseIdentitySpec("999:1", model), Error);
  EXPECT_THROW(ParseLightSpec("sunny"), Error);
  EXPECT_EQ(ParseLightSpec("unlit").model, ShadingModel::kUnlit);
}

}  // namespace
}  // namespace gombf
