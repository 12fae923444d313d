#include "gombf/fitting/detail/frontal_face_detector.h"

#include <spdlog/spdlog.h>

#include <optional>
#include <sstream>

#include <dlib/revision.h>

#include "gombf/core/binary_file.h"
#include "gombf/fitting/detail/cache_directory.h"

namespace gombf::detail {

namespace {

constexpr char kMagic[] = "GOMBFHOG";
constexpr uint32_t kVersion = 1;

}  // namespace

std::filesystem::path FrontalFaceDetectorCacheFile() {
  const std::filesystem::path dir = GombfCacheDirectory();
  if (dir.empty()) return {};
  // dlib's version in the name: another dlib's built-in model is decoded anew.
  return dir / ("dlib-frontal-face-detector-" + std::to_string(DLIB_MAJOR_VERSION) + "." +
                std::to_string(DLIB_MINOR_VERSION) + ".ghog");
}

namespace {

// dlib's own (uncompressed) serialisation of the decoded detector in a gombf container (magic, version,
// CRC-32): a damaged cache file fails the checks and is replaced, never used.
std::optional<dlib::frontal_face_detector> ReadCache(const std::filesystem::path& file) {
  try {
    const Container container = ReadContainer(file, kMagic, kVersion, kVersion);
    const auto& bytes = container.Section("DLIB", file.string()).bytes;
    std::istringstream in(std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    dlib::frontal_face_detector detector;
    dlib::deserialize(detector, in);
    return detector;
  } catch (const std::exception& e) {
    spdlog::warn("{}: not used, decoding dlib's face detector again: {}", file.string(), e.what());
    return std::nullopt;
  }
}

void WriteCache(const std::filesystem::path& file, const dlib::frontal_face_detector& detector) {
  try {
    std::ostringstream out;
    dlib::serialize(detector, out);
    const std::string bytes = out.str();
    Container container;
    container.magic = kMagic;
    container.version = kVersion;
    container.sections.push_back({"DLIB", std::vector<uint8_t>(bytes.begin(), bytes.end())});
    WriteContainer(file, container);
  } catch (const std::exception& e) {
    spdlog::debug("{}: cannot cache dlib's face detector: {}", file.string(), e.what());
  }
}

}  // namespace

dlib::frontal_face_detector LoadFrontalFaceDetector(const std::filesystem::path& file) {
  if (!file.empty() && std::filesystem::exists(file))
    if (auto cached = ReadCache(file)) return std::move(*cached);
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  if (!file.empty()) WriteCache(file, detector);
  return detector;
}

const dlib::frontal_face_detector& SharedFrontalFaceDetector() {
  static const dlib::frontal_face_detector detector = LoadFrontalFaceDetector(FrontalFaceDetectorCacheFile());
  return detector;
}

}  // namespace gombf::detail
