#include "cli/camera_options.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>

#include "cli/option_ranges.h"
#include "gombf/core/error.h"
#include "gombf/core/value_ranges.h"

namespace gombf::cli {

CameraSpec CameraArgs::Spec() const {
  CameraSpec spec;
  if (!calibration.empty()) {
    GOMBF_CHECK(focal_length_px.empty() && principal_point.empty(),
                "--calibration gives the focal length and principal point: leave out --focal and --principal-point");
    CameraSpec calibrated = CameraSpec::FromCalibrationFile(calibration);
    GOMBF_CHECK(!undistort || calibrated.has_distortion(),
                "--undistort: {} has no non-zero distortion coefficients (distortion_coefficients or distCoeffs)",
                calibration);
    if (calibrated.has_distortion() && !undistort)
      spdlog::warn(
          "{}: the lens distortion coefficients are not removed{}; accuracy suffers near the image "
          "borders",
          calibration, offers_undistort ? " (add --undistort)" : " (undistort the images first)");
    return calibrated;
  }
  GOMBF_CHECK(!undistort, "--undistort needs --calibration (a file with the lens distortion coefficients)");
  std::string described;
  if (!focal_length_px.empty()) {
    double focal = 0;
    char tail = 0;
    GOMBF_CHECK(std::sscanf(focal_length_px.c_str(), "%lf%c", &focal, &tail) == 1 && std::isfinite(focal) && focal > 0,
                "--focal must be a positive number of pixels, not '{}'", focal_length_px);
    spec.focal_length_px = focal;
    described = fmt::format("--focal {}", focal_length_px);
  }
  if (!principal_point.empty()) {
    double x = 0, y = 0;
    char tail = 0;
    GOMBF_CHECK(std::sscanf(principal_point.c_str(), "%lf,%lf%c", &x, &y, &tail) == 2,
                "--principal-point must look like 320,240 (pixels), not '{}'", principal_point);
    spec.principal_point_px = Eigen::Vector2d(x, y);
    described += fmt::format("{}--principal-point {}", described.empty() ? "" : " ", principal_point);
  }
  if (!described.empty()) spec.source = described;
  spec.Validate();
  return spec;
}

void AddCameraOptions(CLI::App* command, CameraArgs& args, bool with_undistort) {
  args.offers_undistort = with_undistort;
  if (with_undistort)
    command->add_flag("--undistort", args.undistort,
                      "Remove the --calibration's lens distortion from every frame before tracking (outputs are "
                      "in the undistorted frames)");
  command
      ->add_option("--focal", args.focal_length_px,
                   "Camera focal length in pixels of the input images (default: 1000 px at 640 px width, scaled)")
      ->check(
          NumberIn(kFocalLengthPxRange.lo, kFocalLengthPxRange.hi));  // the rule .gds and calibration files follow too
  command
      ->add_option("--principal-point", args.principal_point,
                   "Camera principal point X,Y in pixels of the input images, inside the image (default: the image "
                   "centre)")
      ->check(NumberListIn(kPrincipalPointPxRange.lo, kPrincipalPointPxRange.hi, false, 2, 2));
  command->add_option("--calibration", args.calibration,
                      fmt::format("OpenCV camera calibration file (YAML/XML/JSON with camera_matrix and "
                                  "image_width/height; scaled to the input's size; lens distortion {})",
                                  with_undistort ? "is removed with --undistort" : "is not removed: undistort first"));
}

}  // namespace gombf::cli
