#include "gombf/geometry/camera.h"

#include <opencv2/core.hpp>

#include <cmath>

#include "gombf/core/error.h"

namespace gombf {

PinholeCamera PinholeCamera::Default(int width, int height) {
  PinholeCamera camera;
  camera.width = width;
  camera.height = height;
  camera.focal_length_px = 1000.0 * width / 640.0;
  camera.cx = width / 2.0;
  camera.cy = height / 2.0;
  return camera;
}

Eigen::Matrix2Xd PinholeCamera::Project(const Eigen::Matrix3Xd& points_in_cam) const {
  Eigen::Matrix2Xd pixels(2, points_in_cam.cols());
  for (Eigen::Index i = 0; i < points_in_cam.cols(); ++i) pixels.col(i) = Project(Eigen::Vector3d(points_in_cam.col(i)));
  return pixels;
}

Eigen::Matrix3d PinholeCamera::IntrinsicMatrix() const {
  Eigen::Matrix3d K;
  K << focal_length_px, 0, cx, 0, focal_length_px, cy, 0, 0, 1;
  return K;
}

void PinholeCamera::Validate() const {
  GOMBF_CHECK(std::isfinite(focal_length_px) && focal_length_px > 0, "camera: focal length {} must be positive",
              focal_length_px);
  GOMBF_CHECK(std::isfinite(cx) && std::isfinite(cy), "camera: principal point ({}, {}) must be finite", cx, cy);
  GOMBF_CHECK(width > 0 && height > 0, "camera: image size {}x{} must be positive", width, height);
}

void CameraSpec::Validate() const {
  if (focal_length_px)
    GOMBF_CHECK(std::isfinite(*focal_length_px) && *focal_length_px > 0, "camera ({}): focal length {} px must be positive",
                source, *focal_length_px);
  if (principal_point_px)
    GOMBF_CHECK(principal_point_px->allFinite(), "camera ({}): principal point ({}, {}) must be finite", source,
                principal_point_px->x(), principal_point_px->y());
  GOMBF_CHECK(reference_width >= 0 && reference_height >= 0 && (reference_width > 0) == (reference_height > 0),
              "camera ({}): reference image size {}x{} (give both or neither)", source, reference_width,
              reference_height);
}

PinholeCamera CameraSpec::ForImage(int width, int height) const {
  Validate();
  PinholeCamera camera = PinholeCamera::Default(width, height);
  if (is_default()) return camera;
  double scale = 1.0;
  if (reference_width > 0) {
    scale = static_cast<double>(width) / reference_width;
    const double scale_y = static_cast<double>(height) / reference_height;
    GOMBF_CHECK(std::abs(scale - scale_y) <= 0.01 * scale,
                "camera ({}): calibrated at {}x{}, but the images are {}x{} (another aspect ratio)", source,
                reference_width, reference_height, width, height);
  }
  if (focal_length_px) camera.focal_length_px = *focal_length_px * scale;
  if (principal_point_px) {
    camera.cx = principal_point_px->x() * scale;
    camera.cy = principal_point_px->y() * scale;
    GOMBF_CHECK(camera.cx >= 0 && camera.cx <= width && camera.cy >= 0 && camera.cy <= height,
                "camera ({}): principal point ({}, {}) lies outside the {}x{} image", source, camera.cx, camera.cy,
                width, height);
  }
  camera.Validate();
  return camera;
}

CameraSpec CameraSpec::FromCalibrationFile(const std::filesystem::path& path) {
  GOMBF_CHECK(std::filesystem::is_regular_file(path), "camera calibration {}: no such file", path.string());
  cv::FileStorage storage;
  try {
    storage.open(path.string(), cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    Fail("camera calibration {}: not an OpenCV YAML/XML/JSON file ({})", path.string(), e.err);
  }
  GOMBF_CHECK(storage.isOpened(), "camera calibration {}: not an OpenCV YAML/XML/JSON file", path.string());
  const auto node = [&](std::initializer_list<const char*> names) {
    for (const char* name : names)
      if (!storage[name].empty()) return storage[name];
    return cv::FileNode();
  };
  cv::Mat K;
  try {
    node({"camera_matrix", "cameraMatrix", "K"}) >> K;
  } catch (const cv::Exception&) {
    K.release();
  }
  GOMBF_CHECK(K.rows == 3 && K.cols == 3, "camera calibration {}: no 3×3 camera_matrix (or cameraMatrix)", path.string());
  K.convertTo(K, CV_64F);
  const double fx = K.at<double>(0, 0), fy = K.at<double>(1, 1);
  GOMBF_CHECK(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0,
              "camera calibration {}: focal lengths fx = {}, fy = {} must be positive", path.string(), fx, fy);
  GOMBF_CHECK(std::abs(fx - fy) <= 0.05 * std::max(fx, fy),
              "camera calibration {}: fx = {} and fy = {} differ by more than 5% (the pinhole model has square pixels)",
              path.string(), fx, fy);
  CameraSpec spec;
  spec.source = path.filename().string();
  spec.focal_length_px = 0.5 * (fx + fy);
  spec.principal_point_px = Eigen::Vector2d(K.at<double>(0, 2), K.at<double>(1, 2));
  int width = 0, height = 0;
  if (const cv::FileNode size = node({"imageSize", "image_size"}); !size.empty() && size.isSeq() && size.size() == 2) {
    width = static_cast<int>(size[0]);
    height = static_cast<int>(size[1]);
  } else {
    const cv::FileNode w = node({"image_width"}), h = node({"image_height"});
    if (!w.empty() && !h.empty()) {
      width = static_cast<int>(w);
      height = static_cast<int>(h);
    }
  }
  GOMBF_CHECK(width > 0 && height > 0, "camera calibration {}: no image size (image_width and image_height, or imageSize)",
              path.string());
  spec.reference_width = width;
  spec.reference_height = height;
  cv::Mat distortion;
  try {
    node({"distortion_coefficients", "distCoeffs", "D"}) >> distortion;
  } catch (const cv::Exception&) {
    distortion.release();
  }
  if (!distortion.empty() && cv::norm(distortion) > 1e-6) {
    distortion.convertTo(distortion, CV_64F);
    GOMBF_CHECK(distortion.total() == 4 || distortion.total() == 5 || distortion.total() == 8 ||
                    distortion.total() == 12 || distortion.total() == 14,
                "camera calibration {}: {} distortion coefficients (OpenCV uses 4, 5, 8, 12 or 14)", path.string(),
                distortion.total());
    GOMBF_CHECK(cv::checkRange(distortion), "camera calibration {}: distortion coefficients are not finite",
                path.string());
    spec.distortion_coefficients.assign(distortion.ptr<double>(), distortion.ptr<double>() + distortion.total());
  }
  spec.Validate();
  return spec;
}

}  // namespace gombf
