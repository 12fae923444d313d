#include "gombf/io/image_io.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"

namespace gombf {

namespace {
std::string LowerExtension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}
}  // namespace

cv::Mat ReadImage(const std::filesystem::path& path, ImageColor color) {
  GOMBF_CHECK(std::filesystem::exists(path), "{}: image does not exist", path.string());
  GOMBF_CHECK(std::filesystem::is_regular_file(path), "{}: not a regular file (expected an image)", path.string());
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  GOMBF_CHECK(!bytes.empty(), "{}: image file is empty (0 bytes)", path.string());
  const int flags = color == ImageColor::kBgr    ? cv::IMREAD_COLOR
                    : color == ImageColor::kGray ? cv::IMREAD_GRAYSCALE
                                                 : cv::IMREAD_UNCHANGED;
  cv::Mat image;
  try {
    image = cv::imdecode(bytes, flags);
  } catch (const cv::Exception& e) {
    Fail("{}: cannot decode image: {}", path.string(), e.what());
  }
  GOMBF_CHECK(!image.empty(), "{}: cannot decode image ({} bytes; not an image format OpenCV reads, or damaged)",
              path.string(), bytes.size());
  return image;
}

void WriteImage(const std::filesystem::path& path, const cv::Mat& image, int jpeg_quality) {
  GOMBF_CHECK(!image.empty(), "{}: refusing to write an empty image", path.string());
  const std::string extension = LowerExtension(path);
  GOMBF_CHECK(!extension.empty(), "{}: image file name needs an extension (.jpg, .png, …)", path.string());
  std::vector<int> parameters;
  if (extension == ".jpg" || extension == ".jpeg") parameters = {cv::IMWRITE_JPEG_QUALITY, jpeg_quality};
  std::vector<uint8_t> bytes;
  bool encoded = false;
  try {
    encoded = cv::imencode(extension, image, bytes, parameters);
  } catch (const cv::Exception& e) {
    Fail("{}: cannot encode image as {}: {}", path.string(), extension, e.what());
  }
  GOMBF_CHECK(encoded, "{}: cannot encode image as {}", path.string(), extension);
  WriteFileAtomically(path, bytes);
}

bool HasImageExtension(const std::filesystem::path& path) {
  const std::string extension = LowerExtension(path);
  return extension == ".jpg" || extension == ".jpeg" || extension == ".png" || extension == ".bmp";
}

}  // namespace gombf
