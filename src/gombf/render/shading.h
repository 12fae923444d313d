// Illumination for the rasteriser: Phong (ambient + diffuse + specular with shininess, one directional
// light) and second-order spherical-harmonics lighting (9 coefficients per colour channel, Ramamoorthi &
// Hanrahan's irradiance environment maps), plus "unlit" for colours that already contain their lighting
// (photo colours sampled onto a mesh).
//
// Colour space: every colour here (albedo, light colour, SH radiance, the value Shade returns) is LINEAR
// RGB in [0, 1]; the rasteriser converts to sRGB bytes at the end (SrgbFromLinear). Directions are unit
// vectors in the CAMERA frame (x right, y down, z forward; see geometry/rotation.h).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <string>

namespace gombf {

struct PhongLight {
  // Unit vector from the surface toward the light. {0, 0, -1} lights the face from the camera.
  Eigen::Vector3f direction_to_light{0.0f, 0.0f, -1.0f};
  Eigen::Vector3f color{1.0f, 1.0f, 1.0f};
  float ambient = 0.35f;    // k_a: fraction of albedo lit regardless of orientation
  float diffuse = 0.65f;    // k_d
  float specular = 0.15f;   // k_s (white highlight)
  float shininess = 20.0f;  // Phong exponent
  void Validate() const;
};

// Radiance as 9 real SH coefficients per channel (rows: Y00, Y1-1, Y10, Y11, Y2-2, Y2-1, Y20, Y21, Y22 in
// the camera frame; columns R, G, B). Shading evaluates the irradiance E(n) and returns albedo·E(n)/π.
struct SphericalHarmonicsLight {
  Eigen::Matrix<float, 9, 3> radiance = Eigen::Matrix<float, 9, 3>::Zero();
  float specular = 0.0f;  // optional white Phong highlight toward the dominant SH direction
  float shininess = 20.0f;

  // Constant radiance L in every direction (gives E = π·L, so albedo is reproduced).
  static SphericalHarmonicsLight Uniform(const Eigen::Vector3f& radiance_rgb);
  // Irradiance for unit normal n (camera frame), linear RGB.
  Eigen::Vector3f Irradiance(const Eigen::Vector3f& normal) const;
  // Direction of the linear (l = 1) band's luminance: where most light comes from.
  Eigen::Vector3f DominantDirection() const;
  void Validate() const;
};

// The 9 real SH basis functions at unit direction d (same order as SphericalHarmonicsLight::radiance).
std::array<float, 9> ShBasis(const Eigen::Vector3f& d);

// Unit direction (camera frame) of the pixel centre (u, v) of a width×height equirectangular panorama.
// Conventions: the panorama's top row is "up" (camera −y), its centre column looks from the face toward
// the camera (camera −z, i.e. the light that falls on a frontal face), and longitude grows toward the
// image's right side (camera +x) from there.
Eigen::Vector3f EquirectangularDirection(double u, double v, int width, int height);

// Projects an equirectangular environment image (8-bit BGR/gray or float, sRGB-encoded if 8-bit) onto
// SH radiance: L_lm = Σ_pixels L(ω) Y_lm(ω) dω with the solid angle dω of each pixel. `scale` multiplies
// the radiance (exposure). Fails naming `name_for_errors` on an empty or unsupported image.
SphericalHarmonicsLight ProjectEnvironmentToSh(const cv::Mat& environment, float scale = 1.0f,
                                               const std::string& name_for_errors = "environment image");

enum class ShadingModel { kUnlit, kPhong, kSphericalHarmonics };

struct Lighting {
  ShadingModel model = ShadingModel::kPhong;
  PhongLight phong;
  SphericalHarmonicsLight sh;

  static Lighting Unlit() { return Make(ShadingModel::kUnlit, {}, {}); }
  static Lighting Phong(const PhongLight& light) { return Make(ShadingModel::kPhong, light, {}); }
  static Lighting Sh(const SphericalHarmonicsLight& light) {
    return Make(ShadingModel::kSphericalHarmonics, {}, light);
  }
  static Lighting Make(ShadingModel model, const PhongLight& phong, const SphericalHarmonicsLight& sh) {
    Lighting lighting;
    lighting.model = model;
    lighting.phong = phong;
    lighting.sh = sh;
    lighting.Prepare();
    return lighting;
  }

  // Outgoing linear RGB for a surface point: albedo (linear), unit normal facing the viewer, and the unit
  // direction from the point toward the camera. Not clamped (the sRGB conversion clamps).
  // Call Prepare() after changing the fields (the rasteriser does, on its own copy).
  Eigen::Vector3f Shade(const Eigen::Vector3f& albedo, const Eigen::Vector3f& normal,
                        const Eigen::Vector3f& to_viewer) const;
  void Validate() const;
  // Validates and precomputes what Shade needs (the specular cutoff, the SH highlight direction).
  void Prepare();

 private:
  float specular_cutoff_ = 0.0f;
  Eigen::Vector3f dominant_direction_{0.0f, 0.0f, -1.0f};
};

// sRGB transfer functions on [0, 1] (values outside are clamped).
float LinearFromSrgb(float srgb);
float SrgbFromLinear(float linear);
// Linear [0, 1] → sRGB byte through a 4096-entry table (the rasteriser's resolve step; inline).
namespace detail {
inline constexpr int kSrgbTableSize = 4096;
extern const uint8_t* const kSrgbTable;  // kSrgbTableSize + 1 entries
}  // namespace detail
inline uint8_t SrgbByteFromLinear(float linear) {
  const float clamped = linear < 0.0f ? 0.0f : (linear > 1.0f ? 1.0f : linear);
  return detail::kSrgbTable[static_cast<int>(clamped * detail::kSrgbTableSize + 0.5f)];
}
// sRGB byte → linear, exact table.
float LinearFromSrgbByte(uint8_t srgb);

}  // namespace gombf
