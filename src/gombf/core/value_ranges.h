// The valid ranges of values that both the command line and gombf's files carry (camera intrinsics,
// image sizes, expression weights, …), in one place: cli/option_ranges attaches them to options and
// the file readers (.gds, calibration files, .gmbf, .gfm) check every field against the same rule, so
// a value refused as an option is refused inside a file too.
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <string>

namespace gombf {

// A closed range [lo, hi] of finite numbers (NaN and ±inf are never inside).
struct ValueRange {
  double lo;
  double hi;

  constexpr bool Contains(double value) const { return value >= lo && value <= hi; }  // false for NaN
  std::string ToString() const { return fmt::format("[{}, {}]", lo, hi); }
};

// Camera focal length, pixels (`--focal`, a .gds sample's focal_length_px, a calibration's fx and fy).
inline constexpr ValueRange kFocalLengthPxRange{1, 100000};
// Principal point coordinates, pixels (`--principal-point`; once the image size is known it must also lie
// inside the image).
inline constexpr ValueRange kPrincipalPointPxRange{0, 100000};
// An image side in pixels, as files record it (a .gds sample's width/height, a calibration's size).
inline constexpr ValueRange kImageSidePxRange{1, 100000};
// Expression blendshape weights δ.
inline constexpr ValueRange kExpressionWeightRange{0, 1};
// Identity coefficients α: within 10 standard deviations of the model's identity mode (|α_i| ≤ 10 σ_i),
// checked where the model is known; a file read without its model refuses |α_i| > 1000 (absurd for any).
inline constexpr double kMaxIdentitySigmas = 10;
inline constexpr ValueRange kIdentityCoefficientRange{-1000, 1000};
// Euler angles (yaw, pitch, roll), radians: one turn either way.
inline constexpr ValueRange kEulerAngleRadRange{-2 * M_PI, 2 * M_PI};
// A translation coordinate of the face, cm (100 m either way).
inline constexpr ValueRange kTranslationCmRange{-10000, 10000};
// A 2D landmark or displacement coordinate, pixels (far outside any image, never NaN or absurd).
inline constexpr ValueRange kLandmarkPxRange{-1e6, 1e6};

// "FILE: FIELD[INDEX] = VALUE is not in [lo, hi]" (INDEX left out when negative), what every reader says.
inline std::string OutOfRangeMessage(const std::string& file, const std::string& field, long index, double value,
                                     const ValueRange& range) {
  const std::string name = index < 0 ? field : fmt::format("{}[{}]", field, index);
  return fmt::format("{}: {} = {} is not in {}{}", file, name, value, range.ToString(),
                     std::isfinite(value) ? "" : " (not a finite number)");
}

}  // namespace gombf
