#include "gombf/io/training_set.h"

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "gombf/core/binary_file.h"
#include "gombf/core/random.h"
#include "gombf/io/detail/training_set_codec.h"
#include "error_message.h"
#include "test_support.h"

namespace gombf {
namespace {

TrainingSet MakeSet(const std::filesystem::path& folder, int count = 3, uint64_t seed = 1) {
  Rng rng(seed);
  TrainingSet set;
  set.model_fingerprint = 0x0123456789abcdefull;
  set.expression_names = {"jawOpen", "eyeBlink_L", "mouthSmile_R"};
  for (int i = 0; i < count; ++i) {
    TrainingSample s;
    // One below the folder (stored relative), one outside it (absolute), one without an image.
    if (i % 3 == 0) s.image = folder / "images" / ("face" + std::to_string(i) + ".jpg");
    if (i % 3 == 1) s.image = "/elsewhere/photo.png";
    s.camera.focal_length_px = 1000 + UniformDouble(rng);
    s.camera.cx = 320.25;
    s.camera.cy = 239.75;
    s.camera.width = 640;
    s.camera.height = 480;
    s.identity = Eigen::VectorXd::NullaryExpr(5, [&] { return StandardNormal(rng); });
    s.expression = Eigen::VectorXd::NullaryExpr(3, [&] { return UniformDouble(rng); });
    s.rotation = {.yaw = 0.1, .pitch = -0.2, .roll = 1.0 / 3.0};
    s.translation_cm = Eigen::Vector3d(1.5, -2.25, 60.0 + i);
    s.displacement_px = Landmarks2D::NullaryExpr([&] { return StandardNormal(rng); });
    s.landmarks_px = Landmarks2D::NullaryExpr([&] { return UniformDouble(rng, 0, 640); });
    s.fit_residual = 0.0125 * i;
    s.source = i % 2 ? "synth-phong" : "helen-train";
    set.samples.push_back(s);
  }
  return set;
}

void ExpectSameSets(const TrainingSet& a, const TrainingSet& b) {
  EXPECT_EQ(a.model_fingerprint, b.model_fingerprint);
  EXPECT_EQ(a.expression_names, b.expression_names);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (size_t i = 0; i < a.samples.size(); ++i) {
    const auto &x = a.samples[i], &y = b.samples[i];
    EXPECT_EQ(x.image, y.image) << i;
    EXPECT_EQ(x.camera.focal_length_px, y.camera.focal_length_px);
    EXPECT_EQ(x.camera.cx, y.camera.cx);
    EXPECT_EQ(x.camera.cy, y.camera.cy);
    EXPECT_EQ(x.camera.width, y.camera.width);
    EXPECT_EQ(x.camera.height, y.camera.height);
    EXPECT_EQ(x.identity, y.identity);
    EXPECT_EQ(x.expression, y.expression);
    EXPECT_EQ(x.rotation, y.rotation);
    EXPECT_EQ(x.translation_cm, y.translation_cm);
    EXPECT_EQ(x.displacement_px, y.displacement_px);
    EXPECT_EQ(x.landmarks_px, y.landmarks_px);
    EXPECT_EQ(x.fit_residual, y.fit_residual);
    EXPECT_EQ(x.source, y.source);
    EXPECT_EQ(x.pixel_origin, y.pixel_origin);
    EXPECT_EQ(x.mirrored, y.mirrored);
    EXPECT_EQ(x.image_scale, y.image_scale);
  }
}

TEST(TrainingSet, RoundTripIsExact) {
  const auto dir = testing::ScratchDir("training_set_round_trip");
  TrainingSet set = MakeSet(dir, 7);
  for (size_t i = 0; i < set.samples.size(); ++i) {
    set.samples[i].pixel_origin = i % 2 ? 0.0 : 1.0;
    set.samples[i].mirrored = i % 3 == 1;
    set.samples[i].image_scale = i % 3 == 2 ? 0.375 : 1.0;
  }
  const auto path = dir / "set.gds";
  WriteTrainingSet(path, set);
  ExpectSameSets(set, ReadTrainingSet(path));
}

// A set without random values whose bytes do not depend on where the test runs: one image below the
// folder (stored relative), one absolute, one sample without an image and with a scaled, mirrored view.
TrainingSet MakeLayoutSet(const std::filesystem::path& folder) {
  TrainingSet set;
  set.model_fingerprint = 0xfedcba9876543210ull;
  set.expression_names = {"jawOpen", "eyeBlink_L"};
  for (int i = 0; i < 3; ++i) {
    TrainingSample s;
    if (i == 0) s.image = folder / "images" / "face0.jpg";
    if (i == 1) s.image = "/elsewhere/photo.png";
    s.camera = {.focal_length_px = 987.5 + i, .cx = 320.25, .cy = 239.75 - i, .width = 640, .height = 480 + i};
    s.identity = Eigen::Vector3d(0.5, -1.25, 2.0 + i);
    s.expression = Eigen::Vector2d(0.125, 0.75 - 0.25 * i);
    s.rotation = {.yaw = 0.125 * (i + 1), .pitch = -0.2, .roll = 1.0 / 3.0};
    s.translation_cm = Eigen::Vector3d(1.5, -2.25, 60.0 + i);
    for (int k = 0; k < kNumLandmarks; ++k) {
      s.displacement_px.col(k) = Eigen::Vector2d(0.0625 * k - 0.375, 0.5 - 0.03125 * k + i);
      s.landmarks_px.col(k) = Eigen::Vector2d(100 + 3.5 * k, 400 - 2.25 * k + i);
    }
    s.fit_residual = 0.0125 * i;
    s.source = i == 1 ? "synth-phong" : "helen-train";
    s.pixel_origin = i == 1 ? 0 : 1;
    s.mirrored = i == 2;
    s.image_scale = i == 2 ? 0.5 : 1;
    set.samples.push_back(s);
  }
  return set;
}

// The .gds bytes are the documented field-by-field layout (ARCHITECTURE.md, "SMPL"), whatever types
// TrainingSample holds (the camera is a PinholeCamera and the rotation EulerAngles since issue 14; before,
// five and three loose numbers): built here by hand, and pinned by the size and Fingerprint64 that the
// encoder of the loose fields gave for this set (commit 83a4a6c).
constexpr size_t kLayoutSetSize = 7328;
constexpr uint64_t kLayoutSetFingerprint = 0x7ea57f9c35947ffdull;

TEST(TrainingSet, BytesAreTheFieldByFieldLayout) {
  const auto dir = testing::ScratchDir("training_set_layout");
  const TrainingSet set = MakeLayoutSet(dir);
  const std::vector<uint8_t> bytes = detail::EncodeTrainingSet(set, dir);

  ByteWriter head;
  head.Put<uint64_t>(set.model_fingerprint);
  head.Put<uint64_t>(set.expression_names.size());
  for (const auto& name : set.expression_names) head.PutString(name);
  head.Put<uint64_t>(set.samples.size());
  ByteWriter records;
  // Path kind (1 relative to the .gds folder, 2 absolute, 0 none) and the stored path.
  const std::vector<std::pair<uint8_t, std::string>> paths = {
      {1, "images/face0.jpg"}, {2, "/elsewhere/photo.png"}, {0, ""}};
  for (size_t i = 0; i < set.samples.size(); ++i) {
    const TrainingSample& s = set.samples[i];
    records.Put<uint8_t>(paths[i].first);
    records.PutString(paths[i].second);
    records.Put<double>(s.camera.focal_length_px);
    records.Put<double>(s.camera.cx);
    records.Put<double>(s.camera.cy);
    records.Put<int32_t>(s.camera.width);
    records.Put<int32_t>(s.camera.height);
    const auto put_doubles = [&](const double* values, size_t count) {
      records.PutArray(std::span<const double>(values, count));
    };
    put_doubles(s.identity.data(), s.identity.size());
    put_doubles(s.expression.data(), s.expression.size());
    const double rotation[3] = {s.rotation.yaw, s.rotation.pitch, s.rotation.roll};
    put_doubles(rotation, 3);
    put_doubles(s.translation_cm.data(), 3);
    put_doubles(s.displacement_px.data(), s.displacement_px.size());  // column-major: x0, y0, x1, …
    put_doubles(s.landmarks_px.data(), s.landmarks_px.size());
    records.Put<double>(s.fit_residual);
    records.PutString(s.source);
    records.Put<double>(s.pixel_origin);
    records.Put<uint8_t>(s.mirrored ? 1 : 0);
    records.Put<double>(s.image_scale);
  }
  Container container{.magic = kTrainingSetMagic, .version = 2, .sections = {}};
  container.sections.push_back({"HEAD", head.bytes()});
  container.sections.push_back({"SMPL", records.bytes()});
  EXPECT_EQ(bytes, EncodeContainer(container));
  EXPECT_EQ(bytes.size(), kLayoutSetSize);
  EXPECT_EQ(Fingerprint64(bytes), kLayoutSetFingerprint);
  // And the bytes read back into the same values.
  ExpectSameSets(set, detail::DecodeTrainingSet(bytes, dir, "layout"));
}

TEST(TrainingSet, ImagePathsBelowTheFolderAreStoredRelative) {
  const auto dir = testing::ScratchDir("training_set_relative");
  WriteTrainingSet(dir / "set.gds", MakeSet(dir, 2));
  // Moving the folder keeps the images found: the stored path is relative to the .gds.
  const auto moved = dir.parent_path() / "training_set_relative_moved";
  std::filesystem::remove_all(moved);
  std::filesystem::rename(dir, moved);
  const TrainingSet back = ReadTrainingSet(moved / "set.gds");
  EXPECT_EQ(back.samples[0].image, moved / "images" / "face0.jpg");
  EXPECT_EQ(back.samples[1].image, std::filesystem::path("/elsewhere/photo.png"));
  std::filesystem::remove_all(moved);
}

TEST(TrainingSet, EmptySetRoundTrips) {
  const auto dir = testing::ScratchDir("training_set_empty");
  TrainingSet set;
  set.model_fingerprint = 42;
  WriteTrainingSet(dir / "empty.gds", set);
  ExpectSameSets(set, ReadTrainingSet(dir / "empty.gds"));
}

TEST(TrainingSet, RejectsTruncationAndBitFlipsNamingTheFile) {
  const auto dir = testing::ScratchDir("training_set_corrupt");
  const auto bytes = detail::EncodeTrainingSet(MakeSet(dir, 2), dir);
  for (size_t size : {size_t{0}, size_t{10}, bytes.size() / 2, bytes.size() - 1}) {
    const auto path = dir / "cut.gds";
    WriteFileAtomically(path, std::span(bytes).first(size));
    EXPECT_NE(testing::ErrorMessageOf([&] { ReadTrainingSet(path); }).find("cut.gds"), std::string::npos) << size;
  }
  for (size_t at : {size_t{20}, bytes.size() / 3, bytes.size() - 10}) {
    auto flipped = bytes;
    flipped[at] ^= 0x04;
    const auto path = dir / "flipped.gds";
    WriteFileAtomically(path, flipped);
    const std::string message = testing::ErrorMessageOf([&] { ReadTrainingSet(path); });
    EXPECT_NE(message.find("flipped.gds"), std::string::npos) << message;
    EXPECT_NE(message.find("checksum"), std::string::npos) << message;
  }
  EXPECT_NE(testing::ErrorMessageOf([&] { ReadTrainingSet(dir / "absent.gds"); }).find("does not exist"),
            std::string::npos);
}

TEST(TrainingSet, RejectsNaNNamingSampleAndField) {
  const auto dir = testing::ScratchDir("training_set_nan");
  TrainingSet set = MakeSet(dir, 3);
  set.samples[2].translation_cm[1] = std::numeric_limits<double>::quiet_NaN();
  // The writer refuses it…
  const std::string on_write = testing::ErrorMessageOf([&] { WriteTrainingSet(dir / "nan.gds", set); });
  EXPECT_NE(on_write.find("sample 2: translation_cm[1]"), std::string::npos) << on_write;
  EXPECT_FALSE(std::filesystem::exists(dir / "nan.gds"));
  // …and so does the reader, for a file written by something else.
  WriteFileAtomically(dir / "nan.gds", detail::EncodeTrainingSet(set, dir));
  const std::string on_read = testing::ErrorMessageOf([&] { ReadTrainingSet(dir / "nan.gds"); });
  EXPECT_NE(on_read.find("nan.gds"), std::string::npos) << on_read;
  EXPECT_NE(on_read.find("sample 2: translation_cm[1] = nan is not in [-10000, 10000] (not a finite number)"),
            std::string::npos)
      << on_read;

  set = MakeSet(dir, 3);
  set.samples[1].landmarks_px(0, 5) = std::numeric_limits<double>::infinity();
  WriteFileAtomically(dir / "inf.gds", detail::EncodeTrainingSet(set, dir));
  EXPECT_NE(testing::ErrorMessageOf([&] { ReadTrainingSet(dir / "inf.gds"); }).find("sample 1: landmarks_px[10]"),
            std::string::npos);
}

// Issue 13 class 5: a value outside its range (the options' rules, core/value_ranges.h) is refused on read
// and on write, naming the file, the sample, the field, the index and the value.
TEST(TrainingSet, RejectsEveryFieldOutsideItsRange) {
  const auto dir = testing::ScratchDir("training_set_ranges");
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* expected;
    std::function<void(TrainingSample&)> damage;
  };
  const std::vector<Case> cases = {
      {"focal_length_px = 0 is not in [1, 100000]", [](TrainingSample& s) { s.camera.focal_length_px = 0; }},
      {"focal_length_px = -500 is not in [1, 100000]", [](TrainingSample& s) { s.camera.focal_length_px = -500; }},
      {"focal_length_px = 1000000000 is not in [1, 100000]", [](TrainingSample& s) { s.camera.focal_length_px = 1e9; }},
      {"focal_length_px = inf is not in", [&](TrainingSample& s) { s.camera.focal_length_px = inf; }},
      {"cx = 5000 is not in [-1, 641]", [](TrainingSample& s) { s.camera.cx = 5000; }},
      {"cy = -300 is not in [-1, 481]", [](TrainingSample& s) { s.camera.cy = -300; }},
      {"cy = nan is not in", [&](TrainingSample& s) { s.camera.cy = nan; }},
      {"width = 0 is not in [1, 100000]", [](TrainingSample& s) { s.camera.width = 0; }},
      {"height = -4 is not in [1, 100000]", [](TrainingSample& s) { s.camera.height = -4; }},
      {"width = 2000000 is not in [1, 100000]", [](TrainingSample& s) { s.camera.width = 2000000; }},
      {"identity[3] = 10000000 is not in [-1000, 1000]", [](TrainingSample& s) { s.identity[3] = 1e7; }},
      {"identity[0] = -inf is not in", [&](TrainingSample& s) { s.identity[0] = -inf; }},
      {"expression[1] = 1.5 is not in [0, 1]", [](TrainingSample& s) { s.expression[1] = 1.5; }},
      {"expression[2] = -0.25 is not in [0, 1]", [](TrainingSample& s) { s.expression[2] = -0.25; }},
      {"expression[0] = nan is not in [0, 1]", [&](TrainingSample& s) { s.expression[0] = nan; }},
      {"rotation[0] = 100 is not in [-6.28", [](TrainingSample& s) { s.rotation.yaw = 100; }},
      {"rotation[2] = nan is not in", [&](TrainingSample& s) { s.rotation.roll = nan; }},
      {"translation_cm[0] = 100000000 is not in [-10000, 10000]", [](TrainingSample& s) { s.translation_cm[0] = 1e8; }},
      {"translation_cm[2] = -60 is not positive", [](TrainingSample& s) { s.translation_cm[2] = -60; }},
      {"displacement_px[7] = 1000000000000 is not in [-1000000, 1000000]",
       [](TrainingSample& s) { s.displacement_px(1, 3) = 1e12; }},
      {"landmarks_px[0] = nan is not in", [&](TrainingSample& s) { s.landmarks_px(0, 0) = nan; }},
      {"fit_residual = -1 is not in [0, 1000000]", [](TrainingSample& s) { s.fit_residual = -1; }},
      {"pixel_origin = 0.5 is not 0 or 1", [](TrainingSample& s) { s.pixel_origin = 0.5; }},
      {"image_scale = 0 is not in (0.01, 16]", [](TrainingSample& s) { s.image_scale = 0; }},
  };
  for (const Case& c : cases) {
    TrainingSet set = MakeSet(dir, 3);
    c.damage(set.samples[2]);
    const auto path = dir / "bad.gds";
    WriteFileAtomically(path, detail::EncodeTrainingSet(set, dir));
    const std::string on_read = testing::ErrorMessageOf([&] { ReadTrainingSet(path); });
    EXPECT_NE(on_read.find(path.string() + ": sample 2: " + c.expected), std::string::npos) << on_read;
    const std::string on_write = testing::ErrorMessageOf([&] { WriteTrainingSet(dir / "never.gds", set); });
    EXPECT_NE(on_write.find(c.expected), std::string::npos) << on_write;
    EXPECT_FALSE(std::filesystem::exists(dir / "never.gds"));
  }
}

// Issue 13 class 6: a path that is not a readable .gds says why (not std::bad_alloc, not a hang).
TEST(TrainingSet, PathsThatAreNotReadableFilesSayWhy) {
  const auto dir = testing::ScratchDir("training_set_paths");
  std::filesystem::create_directories(dir / "folder.gds");
  WriteFileAtomically(dir / "empty.gds", std::span<const uint8_t>());
  ASSERT_EQ(mkfifo((dir / "pipe.gds").c_str(), 0600), 0);
  const auto message = [](const std::filesystem::path& path) {
    return testing::ErrorMessageOf([&] { ReadTrainingSet(path); });
  };
  EXPECT_EQ(message(dir / "folder.gds"), (dir / "folder.gds").string() + ": training set is a directory, not a file");
  EXPECT_EQ(message(dir / "empty.gds"), (dir / "empty.gds").string() + ": training set is empty (0 bytes)");
  EXPECT_EQ(message(dir / "pipe.gds"),
            (dir / "pipe.gds").string() + ": training set is a named pipe (FIFO), not a regular file");
  EXPECT_EQ(message("/dev/null"), "/dev/null: training set is a character device, not a regular file");
  EXPECT_EQ(message(dir / "absent.gds"), (dir / "absent.gds").string() + ": training set does not exist");
}

TEST(TrainingSet, RejectsInconsistentSizes) {
  const auto dir = testing::ScratchDir("training_set_sizes");
  TrainingSet set = MakeSet(dir, 3);
  set.samples[1].identity.resize(4);
  WriteFileAtomically(dir / "identity.gds", detail::EncodeTrainingSet(set, dir));
  const std::string identity = testing::ErrorMessageOf([&] { ReadTrainingSet(dir / "identity.gds"); });
  EXPECT_NE(identity.find("sample 1: identity has 4 coefficients but sample 0 has 5"), std::string::npos) << identity;

  set = MakeSet(dir, 3);
  set.samples[2].expression.resize(2);
  const std::string expression = testing::ErrorMessageOf([&] { WriteTrainingSet(dir / "expression.gds", set); });
  EXPECT_NE(expression.find("sample 2: expression has 2 coefficients but the set names 3 expressions"),
            std::string::npos)
      << expression;
}

// Moving a sample to another pixel origin shifts its 2D labels and principal point alike: the projected
// model plus D still lands on the landmarks, and a round trip restores the sample.
TEST(TrainingSet, PixelOriginShiftsLabelsAndPrincipalPoint) {
  const TrainingSet set = MakeSet("/tmp", 1);
  const TrainingSample& one_based = set.samples[0];
  const TrainingSample zero_based = WithPixelOrigin(one_based, 0);
  EXPECT_EQ(zero_based.pixel_origin, 0);
  EXPECT_DOUBLE_EQ(zero_based.landmarks_px(0, 5), one_based.landmarks_px(0, 5) - 1);
  EXPECT_DOUBLE_EQ(zero_based.camera.cy, one_based.camera.cy - 1);
  EXPECT_EQ(zero_based.displacement_px, one_based.displacement_px);
  EXPECT_EQ(zero_based.rotation, one_based.rotation);
  const TrainingSample back = WithPixelOrigin(zero_based, 1);
  EXPECT_LT((back.landmarks_px - one_based.landmarks_px).cwiseAbs().maxCoeff(), 1e-12);
}

// Version 1 files did not store the origin: synthetic sources read as 0-based, the rest as .pts (1).
TEST(TrainingSet, VersionOneOriginFollowsTheSource) {
  const auto dir = testing::ScratchDir("training_set_v1_origin");
  const TrainingSet set = MakeSet(dir, 4);
  std::vector<uint8_t> bytes = detail::EncodeTrainingSet(set, dir);
  Container container = DecodeContainer(bytes, kTrainingSetMagic, 1, kTrainingSetVersion, "v2");
  // Version 1 records are version 2's without the three trailing fields (f64 origin, u8 mirrored, f64
  // scale): copy each record up to them.
  const std::vector<uint8_t> v2 = container.Section("SMPL", "v2").bytes;
  std::vector<uint8_t> v1;
  ByteReader reader(v2, "v2");
  const auto position = [&] { return v2.size() - reader.Remaining(); };
  for (size_t i = 0; i < set.samples.size(); ++i) {
    const size_t start = position();
    reader.Get<uint8_t>();
    reader.GetString();
    for (int k = 0; k < 3; ++k) reader.Get<double>();
    reader.Get<int32_t>();
    reader.Get<int32_t>();
    for (int k = 0; k < 6; ++k) reader.GetVector<double>();
    reader.Get<double>();
    reader.GetString();
    v1.insert(v1.end(), v2.begin() + start, v2.begin() + position());
    reader.Get<double>();
    reader.Get<uint8_t>();
    reader.Get<double>();
  }
  EXPECT_EQ(reader.Remaining(), 0u);
  for (auto& section : container.sections)
    if (section.tag == "SMPL") section.bytes = v1;
  container.version = 1;
  const TrainingSet read = detail::DecodeTrainingSet(EncodeContainer(container), dir, "v1");
  for (size_t i = 0; i < read.samples.size(); ++i)
    EXPECT_EQ(read.samples[i].pixel_origin, read.samples[i].source.starts_with("synth") ? 0.0 : 1.0) << i;
}

TEST(TrainingSet, MixedOriginsMeetAtTheMajority) {
  TrainingSet set = MakeSet("/tmp", 3);
  set.samples[0].pixel_origin = 0;
  const TrainingSet common = WithCommonPixelOrigin(set);
  for (const auto& sample : common.samples) EXPECT_EQ(sample.pixel_origin, 1);
  EXPECT_DOUBLE_EQ(common.samples[0].landmarks_px(1, 3), set.samples[0].landmarks_px(1, 3) + 1);
  EXPECT_EQ(common.samples[1].landmarks_px, set.samples[1].landmarks_px);
}

// The hold-out is about a fifth of the images, decided by the file name alone.
TEST(TrainingSet, HoldOutIsAFifthByFileName) {
  int held = 0;
  for (int i = 0; i < 2000; ++i) held += IsHeldOutImage(fmt::format("/data/faces/{}_{}.jpg", 1000 + 7 * i, i)) ? 1 : 0;
  EXPECT_NEAR(held / 2000.0, 0.2, 0.03);
  EXPECT_EQ(IsHeldOutImage("/a/b/123.jpg"), IsHeldOutImage("/elsewhere/123.jpg"));
}

TEST(TrainingSet, ReadTrainingSetsConcatenatesAndNamesTheMismatchingFile) {
  const auto dir = testing::ScratchDir("training_set_concat");
  const TrainingSet a = MakeSet(dir, 2, 1), b = MakeSet(dir, 3, 2);
  WriteTrainingSet(dir / "a.gds", a);
  WriteTrainingSet(dir / "b.gds", b);
  const TrainingSet both = ReadTrainingSets({dir / "a.gds", dir / "b.gds"});
  ASSERT_EQ(both.samples.size(), 5u);
  EXPECT_EQ(both.samples[2].landmarks_px, b.samples[0].landmarks_px);
  EXPECT_EQ(both.samples[1].identity, a.samples[1].identity);

  TrainingSet other_model = b;
  other_model.model_fingerprint ^= 1;
  WriteTrainingSet(dir / "other_model.gds", other_model);
  const std::string model = testing::ErrorMessageOf([&] {
    ReadTrainingSets({dir / "a.gds", dir / "other_model.gds"});
  });
  EXPECT_NE(model.find("other_model.gds: made with a different face model"), std::string::npos) << model;

  TrainingSet other_names = b;
  other_names.expression_names[1] = "browDown_L";
  WriteTrainingSet(dir / "other_names.gds", other_names);
  const std::string names = testing::ErrorMessageOf([&] {
    ReadTrainingSets({dir / "a.gds", dir / "other_names.gds"});
  });
  EXPECT_NE(names.find("other_names.gds: expression names differ"), std::string::npos) << names;
  EXPECT_NE(names.find("'browDown_L' vs 'eyeBlink_L'"), std::string::npos) << names;
}

}  // namespace
}  // namespace gombf
