// The process-wide HOG face detector and its cache (fitting/detail/frontal_face_detector.h): the cached
// detector equals dlib's own, a damaged cache is refused and replaced.
#include "gombf/fitting/detail/frontal_face_detector.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "test_support.h"

namespace gombf {
namespace {

std::string Serialized(const dlib::frontal_face_detector& detector) {
  std::ostringstream out;
  dlib::serialize(detector, out);
  return out.str();
}

TEST(FrontalFaceDetector, CachedEqualsDlibsAndDamagedCacheIsReplaced) {
  const std::filesystem::path dir = testing::ScratchDir("frontal_face_detector");
  const std::filesystem::path cache = dir / "hog.ghog";
  std::filesystem::remove(cache);
  const std::string reference = Serialized(dlib::get_frontal_face_detector());
  EXPECT_EQ(Serialized(detail::LoadFrontalFaceDetector(cache)), reference);  // decoded, cache written
  ASSERT_TRUE(std::filesystem::exists(cache));
  EXPECT_EQ(Serialized(detail::LoadFrontalFaceDetector(cache)), reference);  // read from the cache
  // A flipped byte in the payload: the CRC refuses the file; the detector is decoded again and re-cached.
  const auto size = std::filesystem::file_size(cache);
  {
    std::fstream file(cache, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(static_cast<std::streamoff>(size / 2));
    file.put('\x5a');
  }
  EXPECT_EQ(Serialized(detail::LoadFrontalFaceDetector(cache)), reference);
  EXPECT_EQ(Serialized(detail::LoadFrontalFaceDetector(cache)), reference);
  // Truncated: the same.
  std::filesystem::resize_file(cache, size / 3);
  EXPECT_EQ(Serialized(detail::LoadFrontalFaceDetector(cache)), reference);
  EXPECT_EQ(std::filesystem::file_size(cache), size);
  EXPECT_EQ(Serialized(detail::SharedFrontalFaceDetector()), reference);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace gombf
