#include "gombf/io/image_io.h"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"

namespace gombf {

namespace {
std::string LowerExtension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

// A JPEG (starts with SOI, FF D8) whose marker structure ends before its EOI marker (FF D9): libjpeg decodes such
// a file partly, with a warning only, and fills the missing rows grey. Walks the segments (length-prefixed) and the
// entropy-coded data after each SOS (where FF 00 is a stuffed byte and FF D0..D7 a restart marker), so data after
// the EOI (thumbnails, padding) does not matter and a truncated progressive JPEG is caught too. Returns the reason,
// or "" for a complete file or a file that is not a JPEG.
std::string JpegTruncation(const std::vector<uint8_t>& b) {
  if (b.size() < 2 || b[0] != 0xFF || b[1] != 0xD8) return {};
  size_t i = 2;
  while (true) {
    // The next marker: FF (fill bytes FF allowed) then the code.
    while (i < b.size() && b[i] != 0xFF) ++i;  // tolerate junk between segments as libjpeg does
    while (i < b.size() && b[i] == 0xFF) ++i;
    if (i >= b.size()) return fmt::format("no end-of-image marker; the file ends after {} bytes", b.size());
    const uint8_t code = b[i++];
    if (code == 0xD9) return {};                                   // EOI
    if (code == 0x01 || (code >= 0xD0 && code <= 0xD7)) continue;  // TEM, RSTn: no length
    if (i + 2 > b.size()) return fmt::format("segment FF{:02X} cut at byte {} of {}", code, i, b.size());
    const size_t length = (size_t(b[i]) << 8) | b[i + 1];
    if (length < 2 || i + length > b.size())
      return fmt::format("segment FF{:02X} of {} bytes cut at byte {}", code, length, b.size());
    i += length;
    if (code == 0xDA) {  // SOS: entropy-coded data up to the next marker other than FF 00 and RSTn
      while (true) {
        while (i < b.size() && b[i] != 0xFF) ++i;
        if (i + 1 >= b.size())
          return fmt::format("image data cut off: no end-of-image marker after {} bytes", b.size());
        size_t j = i + 1;
        while (j < b.size() && b[j] == 0xFF) ++j;
        if (j >= b.size()) return fmt::format("image data cut off: no end-of-image marker after {} bytes", b.size());
        if (b[j] == 0x00 || (b[j] >= 0xD0 && b[j] <= 0xD7)) {
          i = j + 1;
          continue;
        }
        i = j - 1;  // at the FF of the marker that ends the scan
        break;
      }
    }
  }
}

// A PNG (8-byte signature) whose chunk sequence ends before the IEND chunk.
std::string PngTruncation(const std::vector<uint8_t>& b) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (b.size() < 8 || !std::equal(kSignature, kSignature + 8, b.begin())) return {};
  size_t i = 8;
  while (true) {
    if (i + 8 > b.size()) return fmt::format("no IEND chunk; the file ends after {} bytes", b.size());
    const size_t length = (size_t(b[i]) << 24) | (size_t(b[i + 1]) << 16) | (size_t(b[i + 2]) << 8) | b[i + 3];
    const std::string type(reinterpret_cast<const char*>(&b[i + 4]), 4);
    if (i + 12 + length > b.size())
      return fmt::format("chunk {} of {} bytes cut off: the file ends after {} bytes", type, length, b.size());
    if (type == "IEND") return {};
    i += 12 + length;
  }
}
}  // namespace

cv::Mat ReadImage(const std::filesystem::path& path, ImageColor color) {
  CheckReadableFile(path, "image");
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  GOMBF_CHECK(!bytes.empty(), "{}: image is empty (0 bytes)", path.string());
  const int flags = color == ImageColor::kBgr    ? cv::IMREAD_COLOR
                    : color == ImageColor::kGray ? cv::IMREAD_GRAYSCALE
                                                 : cv::IMREAD_UNCHANGED;
  if (const std::string reason = JpegTruncation(bytes); !reason.empty())
    Fail("{}: truncated JPEG ({})", path.string(), reason);
  if (const std::string reason = PngTruncation(bytes); !reason.empty())
    Fail("{}: truncated PNG ({})", path.string(), reason);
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
