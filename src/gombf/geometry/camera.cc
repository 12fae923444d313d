#include "gombf/geometry/camera.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string_view>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"
#include "gombf/core/value_ranges.h"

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
  for (Eigen::Index i = 0; i < points_in_cam.cols(); ++i)
    pixels.col(i) = Project(Eigen::Vector3d(points_in_cam.col(i)));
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
    GOMBF_CHECK(std::isfinite(*focal_length_px) && *focal_length_px > 0,
                "camera ({}): focal length {} px must be positive", source, *focal_length_px);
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

namespace {

// The calibration in `storage`, whatever it was opened from; `name` (the file) starts every message.
// Every value is checked against the rules of the matching command-line option (core/value_ranges.h).
// An XML text OpenCV could crash on: the <?xml declaration must close before the next tag, every tag must
// be closed by '>' outside quotes (a tag cut off at the end, "<?xml n=\"0.0\"?>\n<opencv_stoxml n=", made
// OpenCV dereference null) and the root must close last, as OpenCV writes them. `start`: the first
// non-blank byte, a '<'.
void CheckXmlBeforeOpenCv(std::string_view text, size_t start, const std::string& name) {
  if (text.substr(start, 5) == "<?xml") {
    const size_t close = text.find("?>", start), next_tag = text.find('<', start + 1);
    GOMBF_CHECK(close != std::string_view::npos && (next_tag == std::string_view::npos || close < next_tag),
                "camera calibration {}: not an OpenCV XML file (the <?xml declaration is not closed by ?>)", name);
  }
  for (size_t open = start; open != std::string_view::npos; open = text.find('<', open + 1)) {
    char quote = 0;
    size_t close = open + 1;
    for (; close < text.size(); ++close) {
      const char c = text[close];
      if (quote) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '<' || c == '>') {
        break;
      }
    }
    GOMBF_CHECK(close < text.size() && text[close] == '>',
                "camera calibration {}: not an OpenCV XML file (the tag at byte {} is not closed by >)", name, open);
    open = close;
  }
  const size_t end = text.find_last_not_of(" \t\r\n");
  GOMBF_CHECK(text.substr(0, end + 1).ends_with("</opencv_storage>"),
              "camera calibration {}: not an OpenCV XML file (it does not end with </opencv_storage>)", name);
}

// A YAML text OpenCV could hang on: its parser loops forever on some lines its writer never writes
// ("%YAML:1.0\n s: 3\n: !-\n\n", "%YAML:1.0\n n:e\n<sv-\n "). The writer starts every line (after the
// indentation) with a key, a list item, a number, a bracket, a quote, a comment or a directive.
void CheckYamlBeforeOpenCv(std::string_view text, const std::string& name) {
  const auto starts_like_opencv = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) ||
           std::string_view("_-+.\"'[]{}#%").find(c) != std::string_view::npos;
  };
  size_t line_number = 1;
  for (size_t line_start = 0; line_start < text.size(); ++line_number) {
    const size_t line_end = std::min(text.find('\n', line_start), text.size());
    const std::string_view line = text.substr(line_start, line_end - line_start);
    line_start = line_end + 1;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos) continue;
    GOMBF_CHECK(line[first] != ':',
                "camera calibration {}: not an OpenCV YAML file (line {} is an entry without a key)", name,
                line_number);
    GOMBF_CHECK(starts_like_opencv(line[first]),
                "camera calibration {}: not an OpenCV YAML file (line {} starts with '{}', which OpenCV never writes)",
                name, line_number, line[first]);
  }
}

CameraSpec CalibrationFromStorage(cv::FileStorage& storage, const std::string& name) {
  const std::string file = "camera calibration " + name;
  const auto node = [&](std::initializer_list<const char*> names) {
    for (const char* key : names)
      if (!storage[key].empty()) return storage[key];
    return cv::FileNode();
  };
  // A number entry; its text is not cast to int unchecked (a huge value would overflow).
  const auto number = [&](const cv::FileNode& entry, const char* field) {
    GOMBF_CHECK(entry.isInt() || entry.isReal(), "{}: {} is not a number", file, field);
    return static_cast<double>(entry);
  };
  const auto check_in = [&](double value, const char* field, const ValueRange& range) {
    GOMBF_CHECK(range.Contains(value), "{}", OutOfRangeMessage(file, field, -1, value, range));
  };
  // OpenCV allocates rows × cols before it reads a matrix's data, so a declared size like "rows: ~5" (read
  // as a huge count) allocated gigabytes (found by calibration_fuzz): the declared sides are checked first.
  const auto matrix = [&](std::initializer_list<const char*> names, const char* field, int max_side) {
    const cv::FileNode entry = node(names);
    cv::Mat value;
    if (entry.empty()) return value;
    if (entry.isMap())
      for (const char* side : {"rows", "cols"}) {
        const cv::FileNode count = entry[side];
        GOMBF_CHECK(
            !count.empty() && count.isInt() && static_cast<int>(count) >= 1 && static_cast<int>(count) <= max_side,
            "{}: {} {} is not a whole number in [1, {}]", file, field, side, max_side);
      }
    try {
      entry >> value;
    } catch (const cv::Exception&) {
      value.release();
    }
    return value;
  };
  cv::Mat K = matrix({"camera_matrix", "cameraMatrix", "K"}, "camera_matrix", 3);
  GOMBF_CHECK(K.rows == 3 && K.cols == 3 && K.channels() == 1, "{}: no 3×3 camera_matrix (or cameraMatrix)", file);
  K.convertTo(K, CV_64F);
  for (int i = 0; i < 9; ++i)
    GOMBF_CHECK(std::isfinite(K.at<double>(i / 3, i % 3)), "{}: camera_matrix[{}] = {} is not a finite number", file, i,
                K.at<double>(i / 3, i % 3));
  const double fx = K.at<double>(0, 0), fy = K.at<double>(1, 1);
  check_in(fx, "camera_matrix fx", kFocalLengthPxRange);
  check_in(fy, "camera_matrix fy", kFocalLengthPxRange);
  GOMBF_CHECK(std::abs(fx - fy) <= 0.05 * std::max(fx, fy),
              "{}: fx = {} and fy = {} differ by more than 5% (the pinhole model has square pixels)", file, fx, fy);
  CameraSpec spec;
  spec.source = std::filesystem::path(name).filename().string();
  spec.focal_length_px = 0.5 * (fx + fy);
  spec.principal_point_px = Eigen::Vector2d(K.at<double>(0, 2), K.at<double>(1, 2));
  double width = 0, height = 0;
  if (const cv::FileNode size = node({"imageSize", "image_size"}); !size.empty() && size.isSeq() && size.size() == 2) {
    width = number(size[0], "imageSize[0]");
    height = number(size[1], "imageSize[1]");
  } else {
    const cv::FileNode w = node({"image_width"}), h = node({"image_height"});
    GOMBF_CHECK(!w.empty() && !h.empty(), "{}: no image size (image_width and image_height, or imageSize)", file);
    width = number(w, "image_width");
    height = number(h, "image_height");
  }
  check_in(width, "image width", kImageSidePxRange);
  check_in(height, "image height", kImageSidePxRange);
  GOMBF_CHECK(width == std::floor(width) && height == std::floor(height), "{}: image size {}x{} is not whole pixels",
              file, width, height);
  spec.reference_width = static_cast<int>(width);
  spec.reference_height = static_cast<int>(height);
  check_in(K.at<double>(0, 2), "camera_matrix cx", {0, width});
  check_in(K.at<double>(1, 2), "camera_matrix cy", {0, height});
  cv::Mat distortion = matrix({"distortion_coefficients", "distCoeffs", "D"}, "distortion_coefficients", 14);
  if (!distortion.empty()) {
    GOMBF_CHECK(distortion.channels() == 1 && (distortion.rows == 1 || distortion.cols == 1),
                "{}: distortion_coefficients is not a row or column of numbers", file);
    distortion.convertTo(distortion, CV_64F);
    // Checked before the norm: a NaN coefficient made the norm NaN and the coefficients silently dropped.
    for (size_t i = 0; i < distortion.total(); ++i)
      GOMBF_CHECK(std::isfinite(distortion.ptr<double>()[i]),
                  "{}: distortion_coefficients[{}] = {} is not a finite number", file, i, distortion.ptr<double>()[i]);
  }
  if (!distortion.empty() && cv::norm(distortion) > 1e-6) {
    GOMBF_CHECK(distortion.total() == 4 || distortion.total() == 5 || distortion.total() == 8 ||
                    distortion.total() == 12 || distortion.total() == 14,
                "{}: {} distortion coefficients (OpenCV uses 4, 5, 8, 12 or 14)", file, distortion.total());
    spec.distortion_coefficients.assign(distortion.ptr<double>(), distortion.ptr<double>() + distortion.total());
  }
  spec.Validate();
  return spec;
}

// OpenCV's parser errors carry its source location and function ("... in function 'parseKey'"): the
// message keeps only its reason ("Parsing error: Key must start with a letter or _").
std::string OpenCvReason(const cv::Exception& e) {
  std::string reason = e.err.empty() ? e.msg : e.err;
  if (const size_t at = reason.find(" in function"); at != std::string::npos) reason.resize(at);
  return reason;
}

}  // namespace

CameraSpec CameraSpec::FromCalibrationFile(const std::filesystem::path& path) {
  CheckReadableFile(path, "camera calibration file");
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  return FromCalibrationText(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
                             path.string());
}

CameraSpec CameraSpec::FromCalibrationText(std::string_view text, const std::string& name) {
  // cv::FileStorage reads YAML, XML or JSON from memory by their first characters; it needs a NUL-free
  // text (it stops at the first NUL) and fails on an empty one with a raw message of its own.
  GOMBF_CHECK(text.find('\0') == std::string_view::npos,
              "camera calibration {}: not an OpenCV YAML/XML/JSON file (it holds binary data)", name);
  GOMBF_CHECK(text.find_first_not_of(" \t\r\n") != std::string_view::npos,
              "camera calibration {}: not an OpenCV YAML/XML/JSON file (it holds only white space)", name);
  // OpenCV 4.6's parsers crash (null dereference, found by calibration_fuzz) on some malformed texts, e.g.
  // an XML declaration cut by binary bytes. Calibration files are ASCII text, as OpenCV writes them: other
  // bytes are refused before OpenCV parses.
  for (size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    GOMBF_CHECK(
        (c >= 0x20 && c < 0x7f) || c == '\t' || c == '\r' || c == '\n',
        "camera calibration {}: not an OpenCV YAML/XML/JSON file (byte {} is 0x{:02x}: calibration files are ASCII "
        "text)",
        name, i, c);
  }
  // OpenCV 4.6's parsers crash or hang on some malformed texts it never writes (found by calibration_fuzz):
  // XML and YAML are checked lexically first (JSON, starting with '{', goes to OpenCV as it is).
  if (const size_t start = text.find_first_not_of(" \t\r\n"); text[start] == '<')
    CheckXmlBeforeOpenCv(text, start, name);
  else if (text[start] != '{')
    CheckYamlBeforeOpenCv(text, name);
  cv::FileStorage storage;
  try {
    storage.open(std::string(text), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception& e) {
    Fail("camera calibration {}: not an OpenCV YAML/XML/JSON file ({})", name, OpenCvReason(e));
  } catch (const std::exception& e) {
    // OpenCV's parser also throws std::length_error and the like on hostile text (found by calibration_fuzz).
    Fail("camera calibration {}: not an OpenCV YAML/XML/JSON file ({})", name, e.what());
  }
  GOMBF_CHECK(storage.isOpened(), "camera calibration {}: not an OpenCV YAML/XML/JSON file", name);
  try {
    return CalibrationFromStorage(storage, name);
  } catch (const Error&) {
    throw;
  } catch (const cv::Exception& e) {
    Fail("camera calibration {}: unreadable entry ({})", name, OpenCvReason(e));
  } catch (const std::exception& e) {
    Fail("camera calibration {}: unreadable entry ({})", name, e.what());
  }
}

}  // namespace gombf
