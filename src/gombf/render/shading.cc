#include "gombf/render/shading.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "gombf/core/error.h"

namespace gombf {

namespace {

constexpr float kPi = 3.14159265358979323846f;
// Convolution of radiance with the clamped cosine, per band (Ramamoorthi & Hanrahan 2001).
constexpr float kBandFactor[3] = {kPi, 2.0f * kPi / 3.0f, kPi / 4.0f};
constexpr int kBandOf[9] = {0, 1, 1, 1, 2, 2, 2, 2, 2};

bool IsUnitVector(const Eigen::Vector3f& v) { return v.allFinite() && std::abs(v.norm() - 1.0f) < 1e-3f; }

void CheckColor(const Eigen::Vector3f& color, const char* what) {
  GOMBF_CHECK(color.allFinite() && color.minCoeff() >= 0.0f, "lighting: {} ({}, {}, {}) must be finite and >= 0", what,
              color.x(), color.y(), color.z());
}

}  // namespace

void PhongLight::Validate() const {
  GOMBF_CHECK(IsUnitVector(direction_to_light), "Phong light: direction ({}, {}, {}) must be a unit vector",
              direction_to_light.x(), direction_to_light.y(), direction_to_light.z());
  CheckColor(color, "Phong light colour");
  GOMBF_CHECK(std::isfinite(ambient) && ambient >= 0, "Phong light: ambient {} must be >= 0", ambient);
  GOMBF_CHECK(std::isfinite(diffuse) && diffuse >= 0, "Phong light: diffuse {} must be >= 0", diffuse);
  GOMBF_CHECK(std::isfinite(specular) && specular >= 0, "Phong light: specular {} must be >= 0", specular);
  GOMBF_CHECK(std::isfinite(shininess) && shininess >= 1, "Phong light: shininess {} must be >= 1", shininess);
}

std::array<float, 9> ShBasis(const Eigen::Vector3f& d) {
  const float x = d.x(), y = d.y(), z = d.z();
  return {0.282095f,
          0.488603f * y,
          0.488603f * z,
          0.488603f * x,
          1.092548f * x * y,
          1.092548f * y * z,
          0.315392f * (3.0f * z * z - 1.0f),
          1.092548f * x * z,
          0.546274f * (x * x - y * y)};
}

SphericalHarmonicsLight SphericalHarmonicsLight::Uniform(const Eigen::Vector3f& radiance_rgb) {
  SphericalHarmonicsLight light;
  // ∫ L·Y00 dω = L · 0.282095 · 4π.
  light.radiance.row(0) = radiance_rgb.transpose() * (0.282095f * 4.0f * kPi);
  return light;
}

Eigen::Vector3f SphericalHarmonicsLight::Irradiance(const Eigen::Vector3f& normal) const {
  const std::array<float, 9> basis = ShBasis(normal);
  Eigen::Vector3f irradiance = Eigen::Vector3f::Zero();
  for (int i = 0; i < 9; ++i) irradiance += (kBandFactor[kBandOf[i]] * basis[i]) * radiance.row(i).transpose();
  return irradiance;
}

Eigen::Vector3f SphericalHarmonicsLight::DominantDirection() const {
  // Y1-1 ∝ y, Y10 ∝ z, Y11 ∝ x; weight the channels as luminance.
  const Eigen::Vector3f luma(0.2126f, 0.7152f, 0.0722f);
  Eigen::Vector3f direction(radiance.row(3).dot(luma), radiance.row(1).dot(luma), radiance.row(2).dot(luma));
  const float norm = direction.norm();
  return norm > 1e-8f ? Eigen::Vector3f(direction / norm) : Eigen::Vector3f(0, 0, -1);
}

void SphericalHarmonicsLight::Validate() const {
  GOMBF_CHECK(radiance.allFinite(), "SH light: non-finite coefficients");
  GOMBF_CHECK(std::isfinite(specular) && specular >= 0, "SH light: specular {} must be >= 0", specular);
  GOMBF_CHECK(std::isfinite(shininess) && shininess >= 1, "SH light: shininess {} must be >= 1", shininess);
}

Eigen::Vector3f EquirectangularDirection(double u, double v, int width, int height) {
  const double longitude = (u + 0.5) / width * 2.0 * M_PI - M_PI;  // 0 at the centre column
  const double polar = (v + 0.5) / height * M_PI;                  // 0 at the top row (up)
  return Eigen::Vector3f(static_cast<float>(std::sin(polar) * std::sin(longitude)),
                         static_cast<float>(-std::cos(polar)),
                         static_cast<float>(-std::sin(polar) * std::cos(longitude)));
}

SphericalHarmonicsLight ProjectEnvironmentToSh(const cv::Mat& environment, float scale,
                                               const std::string& name_for_errors) {
  GOMBF_CHECK(!environment.empty(), "{}: empty image", name_for_errors);
  GOMBF_CHECK(environment.channels() == 1 || environment.channels() == 3, "{}: {} channels, expected 1 or 3",
              name_for_errors, environment.channels());
  GOMBF_CHECK(std::isfinite(scale) && scale > 0, "{}: scale {} must be positive", name_for_errors, scale);
  // Work in linear float RGB at a size where the sum is cheap and still resolves band 2 exactly enough.
  cv::Mat image;
  if (environment.depth() == CV_8U) {
    cv::Mat lut(1, 256, CV_32F);
    for (int i = 0; i < 256; ++i) lut.at<float>(i) = LinearFromSrgbByte(static_cast<uint8_t>(i));
    cv::LUT(environment, lut, image);  // the output takes the table's float depth
  } else if (environment.depth() == CV_32F || environment.depth() == CV_64F) {
    environment.convertTo(image, CV_32F);  // float images (HDR) are taken as linear radiance
  } else {
    Fail("{}: unsupported pixel depth (use 8-bit or float images)", name_for_errors);
  }
  if (image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  constexpr int kWidth = 128, kHeight = 64;
  if (image.cols != kWidth || image.rows != kHeight) cv::resize(image, image, {kWidth, kHeight}, 0, 0, cv::INTER_AREA);
  Eigen::Matrix<double, 9, 3> sum = Eigen::Matrix<double, 9, 3>::Zero();
  for (int v = 0; v < kHeight; ++v) {
    const double polar = (v + 0.5) / kHeight * M_PI;
    const double solid_angle = (2.0 * M_PI / kWidth) * (M_PI / kHeight) * std::sin(polar);
    const auto* row = image.ptr<cv::Vec3f>(v);
    for (int u = 0; u < kWidth; ++u) {
      const std::array<float, 9> basis = ShBasis(EquirectangularDirection(u, v, kWidth, kHeight));
      const Eigen::Vector3d rgb(row[u][2], row[u][1], row[u][0]);
      GOMBF_CHECK(rgb.allFinite(), "{}: non-finite pixel at ({}, {})", name_for_errors, u, v);
      for (int i = 0; i < 9; ++i) sum.row(i) += (basis[i] * solid_angle) * rgb.transpose();
    }
  }
  SphericalHarmonicsLight light;
  light.radiance = (sum * scale).cast<float>();
  return light;
}

Eigen::Vector3f Lighting::Shade(const Eigen::Vector3f& albedo, const Eigen::Vector3f& normal,
                                const Eigen::Vector3f& to_viewer) const {
  switch (model) {
    case ShadingModel::kUnlit: return albedo;
    case ShadingModel::kPhong: {
      const Eigen::Vector3f& l = phong.direction_to_light;
      const float n_dot_l = normal.dot(l);
      Eigen::Vector3f color = phong.ambient * albedo;
      if (n_dot_l > 0.0f) {
        color += (phong.diffuse * n_dot_l) * albedo;
        const Eigen::Vector3f reflected = 2.0f * n_dot_l * normal - l;
        const float r_dot_v = reflected.dot(to_viewer);
        // Below the cutoff the highlight is under 1/1000 (invisible in 8 bits): skip the pow.
        if (r_dot_v > specular_cutoff_)
          color += Eigen::Vector3f::Constant(phong.specular * std::pow(r_dot_v, phong.shininess));
      }
      return color.cwiseProduct(phong.color);
    }
    case ShadingModel::kSphericalHarmonics: {
      Eigen::Vector3f color = albedo.cwiseProduct(sh.Irradiance(normal)) * (1.0f / kPi);
      if (sh.specular > 0.0f) {
        const Eigen::Vector3f& l = dominant_direction_;
        const float n_dot_l = normal.dot(l);
        if (n_dot_l > 0.0f) {
          const float r_dot_v = (2.0f * n_dot_l * normal - l).dot(to_viewer);
          if (r_dot_v > specular_cutoff_)
            color += Eigen::Vector3f::Constant(sh.specular * std::pow(r_dot_v, sh.shininess));
        }
      }
      return color.cwiseMax(0.0f);
    }
  }
  return albedo;
}

void Lighting::Validate() const {
  if (model == ShadingModel::kPhong) phong.Validate();
  if (model == ShadingModel::kSphericalHarmonics) sh.Validate();
}

void Lighting::Prepare() {
  Validate();
  const float specular = model == ShadingModel::kPhong ? phong.specular : sh.specular;
  const float shininess = model == ShadingModel::kPhong ? phong.shininess : sh.shininess;
  specular_cutoff_ = specular > 1e-3f ? std::pow(1e-3f / specular, 1.0f / shininess) : 2.0f;
  if (model == ShadingModel::kSphericalHarmonics) dominant_direction_ = sh.DominantDirection();
}

float LinearFromSrgb(float srgb) {
  srgb = std::clamp(srgb, 0.0f, 1.0f);
  return srgb <= 0.04045f ? srgb / 12.92f : std::pow((srgb + 0.055f) / 1.055f, 2.4f);
}

float SrgbFromLinear(float linear) {
  linear = std::clamp(linear, 0.0f, 1.0f);
  return linear <= 0.0031308f ? linear * 12.92f : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
}

namespace {
// Built at load time, so the per-pixel lookup has no initialization guard.
const std::vector<uint8_t> kSrgbTableStorage = [] {
  std::vector<uint8_t> t(detail::kSrgbTableSize + 1);
  for (int i = 0; i <= detail::kSrgbTableSize; ++i)
    t[i] = static_cast<uint8_t>(std::lround(255.0f * SrgbFromLinear(static_cast<float>(i) / detail::kSrgbTableSize)));
  return t;
}();
}  // namespace

const uint8_t* const detail::kSrgbTable = kSrgbTableStorage.data();

float LinearFromSrgbByte(uint8_t srgb) {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = LinearFromSrgb(i / 255.0f);
    return t;
  }();
  return table[srgb];
}

}  // namespace gombf
