#include "gombf/fitting/detail/shape_predictor_cache.h"

#include <dlib/serialize.h>
#include <dlib/opencv/cv_image.h>
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cstring>
#include <fstream>
#include <sstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/random.h"
#include "gombf/fitting/detail/dlib_conversions.h"
#include "gombf/fitting/landmark_detector.h"
#include "gombf/io/face_folder.h"
#include "gombf/io/image_io.h"
#include "test_support.h"

namespace gombf {
namespace {

using detail::BuildShapePredictor;
using detail::LoadShapePredictor;
using detail::ParseDlibShapePredictor;
using detail::ShapePredictorArrays;

std::string Serialised(const dlib::shape_predictor& predictor) {
  std::ostringstream out;
  dlib::serialize(predictor, out);
  return out.str();
}

std::string Serialised(const detail::LoadedShapePredictor& predictor) {
  return Serialised(detail::ToDlibShapePredictor(predictor));
}

std::vector<uint8_t> Bytes(const std::string& text) { return {text.begin(), text.end()}; }

// A small predictor made with dlib's own constructor: 5 parts, 3 cascades of 4 depth-2 trees, 7
// feature pixels per cascade, random values (an infinity and a NaN among them, which dlib's float
// encoding has special cases for).
dlib::shape_predictor SmallPredictor(uint64_t seed, bool with_special_values = true) {
  Rng rng(seed);
  const int parts = 5, cascades = 3, trees = 4, splits = 3, features = 7;
  dlib::matrix<float, 0, 1> initial(2 * parts);
  for (long i = 0; i < initial.size(); ++i) initial(i) = static_cast<float>(UniformDouble(rng, 0, 1));
  std::vector<std::vector<dlib::impl::regression_tree>> forests(cascades,
                                                                std::vector<dlib::impl::regression_tree>(trees));
  for (auto& forest : forests)
    for (auto& tree : forest) {
      for (int s = 0; s < splits; ++s)
        tree.splits.push_back({static_cast<unsigned long>(UniformInt(rng, 0, features - 1)),
                               static_cast<unsigned long>(UniformInt(rng, 0, features - 1)),
                               static_cast<float>(UniformDouble(rng, -50, 50))});
      for (int l = 0; l <= splits; ++l) {
        dlib::matrix<float, 0, 1> leaf(2 * parts);
        for (long i = 0; i < leaf.size(); ++i) leaf(i) = static_cast<float>(UniformDouble(rng, -0.1, 0.1));
        tree.leaf_values.push_back(leaf);
      }
    }
  if (with_special_values) {
    forests[0][0].leaf_values[0](0) = std::numeric_limits<float>::infinity();
    forests[0][0].leaf_values[0](1) = std::numeric_limits<float>::quiet_NaN();
  }
  std::vector<std::vector<dlib::vector<float, 2>>> pixels(cascades);
  for (auto& cascade : pixels)
    for (int f = 0; f < features; ++f)
      cascade.emplace_back(static_cast<float>(UniformDouble(rng, -0.5, 1.5)),
                           static_cast<float>(UniformDouble(rng, -0.5, 1.5)));
  return dlib::shape_predictor(initial, forests, pixels);
}

TEST(ShapePredictorCache, ParsedArraysRebuildThePredictorByteForByte) {
  const dlib::shape_predictor original = SmallPredictor(7);
  const std::string bytes = Serialised(original);
  const ShapePredictorArrays arrays = ParseDlibShapePredictor(Bytes(bytes));
  EXPECT_EQ(arrays.sizes, (detail::ShapePredictorSizes{5, 3, 4, 3, 7}));
  EXPECT_EQ(arrays.leaf_values.size(), 3u * 4 * 4 * 10);
  EXPECT_TRUE(std::isinf(arrays.leaf_values[0]));
  EXPECT_TRUE(std::isnan(arrays.leaf_values[1]));
  EXPECT_EQ(Serialised(BuildShapePredictor(arrays.View())), bytes);
}

// Found by UBSan in the ASan build: a cache file's arrays start at any byte of the mapped file, and the
// rebuild loaded uint32_t values from misaligned addresses. Every array is copied here to an odd address;
// the rebuilt predictor must be the same (and, under scripts/sanitize.sh, no load may be misaligned).
TEST(ShapePredictorCache, ArraysAtOddAddressesRebuildTheSamePredictor) {
  const dlib::shape_predictor original = SmallPredictor(11);
  const ShapePredictorArrays arrays = ParseDlibShapePredictor(Bytes(Serialised(original)));
  std::vector<std::vector<uint8_t>> buffers;
  auto odd_copy = [&buffers]<typename T>(const std::vector<T>& values) {
    std::vector<uint8_t>& buffer = buffers.emplace_back(values.size() * sizeof(T) + 1);
    std::memcpy(buffer.data() + 1, values.data(), values.size() * sizeof(T));
    return std::span<const T>(reinterpret_cast<const T*>(buffer.data() + 1), values.size());
  };
  buffers.reserve(6);
  detail::ShapePredictorView view;
  view.sizes = arrays.sizes;
  view.initial_shape = odd_copy(arrays.initial_shape);
  view.split_features = odd_copy(arrays.split_features);
  view.split_thresholds = odd_copy(arrays.split_thresholds);
  view.leaf_values = odd_copy(arrays.leaf_values);
  view.anchors = odd_copy(arrays.anchors);
  view.anchor_offsets = odd_copy(arrays.anchor_offsets);
  EXPECT_EQ(Serialised(BuildShapePredictor(view)), Serialised(original));
}

TEST(ShapePredictorCache, RefusesWhatIsNotAShapePredictor) {
  const std::string bytes = Serialised(SmallPredictor(8));
  for (size_t cut : {size_t{0}, size_t{1}, bytes.size() / 2, bytes.size() - 1}) {
    const std::vector<uint8_t> truncated(bytes.begin(), bytes.begin() + static_cast<long>(cut));
    EXPECT_THROW(ParseDlibShapePredictor(truncated), Error) << "cut at " << cut;
  }
  std::vector<uint8_t> trailing = Bytes(bytes);
  trailing.push_back(0x01);
  EXPECT_THROW(ParseDlibShapePredictor(trailing), Error);
  std::vector<uint8_t> wrong_version = Bytes(bytes);
  wrong_version[1] = 2;  // the leading int 1 is control byte 0x01, then 0x01
  EXPECT_THROW(ParseDlibShapePredictor(wrong_version), Error);
}

TEST(ShapePredictorCache, SecondLoadReadsTheCacheAndGivesTheSamePredictor) {
  const std::filesystem::path dir = testing::ScratchDir("shape_predictor_cache");
  const std::filesystem::path file = dir / "predictor.dat", cache = dir / "cache" / "predictor.gsp";
  const std::string bytes = Serialised(SmallPredictor(9));
  std::ofstream(file, std::ios::binary) << bytes;

  EXPECT_EQ(Serialised(LoadShapePredictor(file, cache)), bytes);
  ASSERT_TRUE(std::filesystem::exists(cache));
  const auto written = std::filesystem::last_write_time(cache);
  EXPECT_EQ(Serialised(LoadShapePredictor(file, cache)), bytes);
  EXPECT_EQ(std::filesystem::last_write_time(cache), written) << "a valid cache is read, not rewritten";

  // A damaged cache fails its checksum: the file is decoded again and the cache replaced.
  std::vector<uint8_t> damaged = ReadFileBytes(cache);
  damaged[damaged.size() / 2] ^= 0x40;
  WriteFileAtomically(cache, damaged);
  EXPECT_EQ(Serialised(LoadShapePredictor(file, cache)), bytes);
  EXPECT_EQ(ReadFileBytes(cache).size(), damaged.size());
  EXPECT_NO_THROW(DecodeContainer(ReadFileBytes(cache), "GOMBFSPR", 1, 1, cache.string()));

  // Another predictor under the same name (new size and time) is not answered from the old cache.
  const std::string other = Serialised(SmallPredictor(10));
  std::filesystem::remove(file);
  std::ofstream(file, std::ios::binary) << other;
  std::filesystem::last_write_time(file, written + std::chrono::seconds(5));
  EXPECT_EQ(Serialised(LoadShapePredictor(file, cache)), other);
}

detail::FlatShapePredictor FlatFrom(const dlib::shape_predictor& predictor) {
  return detail::FlatShapePredictor(ParseDlibShapePredictor(Bytes(Serialised(predictor))));
}

std::vector<dlib::point> Parts(const dlib::full_object_detection& shape) {
  std::vector<dlib::point> parts;
  for (unsigned long i = 0; i < shape.num_parts(); ++i) parts.push_back(shape.part(i));
  return parts;
}

// The flat predictor against dlib's own on random pixels, BGR and grey, with boxes inside, across and
// far larger than the image (a 4,000 px box turns a difference of 1e-4 in the normalised shape into a
// different pixel, so the rounded parts compare the float shapes closely).
TEST(FlatShapePredictor, GivesDlibsLandmarksOnRandomImages) {
  const dlib::shape_predictor original = SmallPredictor(12, /*with_special_values=*/false);
  const detail::FlatShapePredictor flat = FlatFrom(original);
  EXPECT_EQ(flat.num_parts(), 5u);
  cv::Mat bgr(60, 80, CV_8UC3), grey;
  cv::RNG noise(5);
  noise.fill(bgr, cv::RNG::UNIFORM, 0, 256);
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  const dlib::cv_image<dlib::bgr_pixel> bgr_view(bgr);
  const dlib::cv_image<unsigned char> grey_view(grey);
  int compared = 0;
  for (const dlib::rectangle& box : {dlib::rectangle(10, 5, 49, 44), dlib::rectangle(-20, 30, 39, 89),
                                     dlib::rectangle(3, 2, 21, 20), dlib::rectangle(-2000, -1500, 2000, 2500)}) {
    EXPECT_EQ(Parts(flat(bgr_view, box)), Parts(original(bgr_view, box))) << box;
    EXPECT_EQ(Parts(flat(grey_view, box)), Parts(original(grey_view, box))) << box;
    compared += 2;
  }
  EXPECT_EQ(compared, 8);
}

TEST(FlatShapePredictor, RefusesInconsistentArrays) {
  const ShapePredictorArrays arrays = ParseDlibShapePredictor(Bytes(Serialised(SmallPredictor(13))));
  auto flat_from = [](ShapePredictorArrays changed) { return detail::FlatShapePredictor(std::move(changed)); };
  EXPECT_NO_THROW(flat_from(arrays));
  ShapePredictorArrays short_leaves = arrays;
  short_leaves.leaf_values.pop_back();
  EXPECT_THROW(flat_from(short_leaves), Error);
  ShapePredictorArrays bad_split = arrays;
  bad_split.split_features[3] = arrays.sizes.features;
  EXPECT_THROW(flat_from(bad_split), Error);
  ShapePredictorArrays bad_anchor = arrays;
  bad_anchor.anchors[2] = arrays.sizes.parts;
  EXPECT_THROW(flat_from(bad_anchor), Error);
}

// Debian's predictor loaded from the cache (mapped, FlatShapePredictor) gives the landmarks dlib's
// own decoding of the .dat gives, on 12 real afw faces in BGR and grey.
TEST(FlatShapePredictor, DebiansPredictorFromTheCacheGivesDlibsLandmarksOnRealFaces) {
  const std::filesystem::path file = DefaultShapePredictorPath();
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "missing " << file.string() << " (Debian package libdlib-data)";
  GOMBF_REQUIRE_SHARED(afw, "data/faces/afw");
  const std::filesystem::path cache = testing::ScratchDir("flat_shape_predictor") / "debian.gsp";
  std::filesystem::remove(cache);
  LoadShapePredictor(file, cache);  // the first load verifies the arrays and writes the cache
  const detail::LoadedShapePredictor loaded = LoadShapePredictor(file, cache);
  ASSERT_TRUE(std::holds_alternative<detail::FlatShapePredictor>(loaded));
  const auto& flat = std::get<detail::FlatShapePredictor>(loaded);
  dlib::shape_predictor original;
  dlib::deserialize(file.string()) >> original;
  const std::vector<AnnotatedFace> faces = LoadFaceAnnotations(ListFaceFolder(afw));
  ASSERT_GE(faces.size(), 12u);
  for (size_t i = 0; i < 12; ++i) {
    const cv::Mat bgr = ReadImage(faces[i].image);
    cv::Mat grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    const dlib::rectangle box = detail::DlibRectangle(DlibBoxFromLandmarks(faces[i].landmarks_px));
    const dlib::cv_image<dlib::bgr_pixel> bgr_view(bgr);
    const dlib::cv_image<unsigned char> grey_view(grey);
    EXPECT_EQ(Parts(flat(bgr_view, box)), Parts(original(bgr_view, box))) << faces[i].image;
    EXPECT_EQ(Parts(flat(grey_view, box)), Parts(original(grey_view, box))) << faces[i].image;
  }
}

TEST(ShapePredictorCache, DebiansPredictorRebuildsByteForByte) {
  const std::filesystem::path file = DefaultShapePredictorPath();
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "missing " << file.string() << " (Debian package libdlib-data)";
  const std::vector<uint8_t> bytes = ReadFileBytes(file);
  const ShapePredictorArrays arrays = ParseDlibShapePredictor(bytes);
  EXPECT_EQ(arrays.sizes.parts, 68u);
  const std::string rebuilt = Serialised(BuildShapePredictor(arrays.View()));
  ASSERT_EQ(rebuilt.size(), bytes.size());
  EXPECT_EQ(std::memcmp(bytes.data(), rebuilt.data(), bytes.size()), 0);
}

}  // namespace
}  // namespace gombf
