// The pinhole camera: focal length in pixels, principal point, image size.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gombf {

struct PinholeCamera {
  double focal_length_px = 1000.0;
  double cx = 320.0;  // principal point, pixels
  double cy = 240.0;
  int width = 640;
  int height = 480;

  // The developers' default: f = 1000 px at 640 px width, scaled with the width; principal point at
  // the image centre.
  static PinholeCamera Default(int width, int height);

  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_cam) const {
    return {focal_length_px * point_in_cam.x() / point_in_cam.z() + cx,
            focal_length_px * point_in_cam.y() / point_in_cam.z() + cy};
  }
  // Projects every column (3×N camera-frame points → 2×N pixels).
  Eigen::Matrix2Xd Project(const Eigen::Matrix3Xd& points_in_cam) const;
  // The 3×3 intrinsic matrix K.
  Eigen::Matrix3d IntrinsicMatrix() const;
  // Fails with a message if a field is not finite or not positive where it must be.
  void Validate() const;
};

// What the user says about the camera (`--focal`, `--principal-point`, `--calibration`): whatever is
// not given takes the developers' default for the image (PinholeCamera::Default). Values are in pixels
// of an image `reference_width` × `reference_height` (the calibration's size; 0: the images' own size)
// and scale with the images actually used, so a calibration at 1280×720 serves 640×360 frames.
struct CameraSpec {
  std::optional<double> focal_length_px;
  std::optional<Eigen::Vector2d> principal_point_px;
  int reference_width = 0;
  int reference_height = 0;
  std::string source = "default";  // for messages and outputs: "default", "--focal …", the file name
  // Lens distortion of a calibration, OpenCV's order (k1, k2, p1, p2[, k3, …]); empty when none. The
  // pinhole model does not include it: FrameUndistorter (geometry/undistortion.h) removes it from frames.
  std::vector<double> distortion_coefficients;

  bool is_default() const { return !focal_length_px && !principal_point_px; }
  bool has_distortion() const { return !distortion_coefficients.empty(); }
  // The camera for images of this size; fails naming `source` if the result is not valid or the image
  // has another aspect ratio than the reference.
  PinholeCamera ForImage(int width, int height) const;
  // Fails naming the bad value (not finite, focal ≤ 0, reference size negative).
  void Validate() const;

  // An OpenCV calibration file (YAML, XML or JSON as written by cv::FileStorage, e.g. OpenCV's
  // calibration sample): `camera_matrix` (or `cameraMatrix`) 3×3 with fx ≈ fy, and `image_width` /
  // `image_height` (or `imageSize`). The pinhole model has one focal length: fx and fy are averaged
  // (fails if they differ by more than 5%); non-zero lens distortion coefficients are kept in
  // distortion_coefficients (the pinhole model itself ignores them). Fails naming the file and the
  // missing or bad entry.
  static CameraSpec FromCalibrationFile(const std::filesystem::path& path);
  // The same from the file's text (for tests and fuzzing); `name` stands for the file in messages.
  static CameraSpec FromCalibrationText(std::string_view text, const std::string& name);
};

}  // namespace gombf
