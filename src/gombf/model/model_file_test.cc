#include "gombf/model/model_file.h"

#include <gtest/gtest.h>

#include <chrono>
#include <ctime>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "gombf/core/cpu_time.h"
#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "error_message.h"
#include "model_fixture.h"
#include "testing/stand_in_face_models.h"

namespace gombf {
namespace {

void ExpectSameModel(const FaceModel& a, const FaceModel& b) {
  EXPECT_EQ(a.neutral_vertices, b.neutral_vertices);
  EXPECT_EQ(a.identity_basis, b.identity_basis);
  EXPECT_EQ(a.expression_basis, b.expression_basis);
  EXPECT_EQ(a.identity_stddev, b.identity_stddev);
  EXPECT_EQ(a.expression_names, b.expression_names);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.uvs, b.uvs);
  EXPECT_EQ(a.triangle_uvs, b.triangle_uvs);
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (size_t i = 0; i < a.parts.size(); ++i) {
    EXPECT_EQ(a.parts[i].name, b.parts[i].name);
    EXPECT_EQ(a.parts[i].first_vertex, b.parts[i].first_vertex);
    EXPECT_EQ(a.parts[i].vertex_count, b.parts[i].vertex_count);
  }
  EXPECT_EQ(a.landmark_vertex_ids, b.landmark_vertex_ids);
  ASSERT_EQ(a.contour_lines.size(), b.contour_lines.size());
  for (size_t i = 0; i < a.contour_lines.size(); ++i) {
    EXPECT_EQ(a.contour_lines[i].landmark, b.contour_lines[i].landmark);
    EXPECT_EQ(a.contour_lines[i].vertex_ids, b.contour_lines[i].vertex_ids);
  }
  EXPECT_EQ(a.source_description, b.source_description);
  EXPECT_EQ(a.Fingerprint(), b.Fingerprint());
}

using testing::TinyFaceModel;

// Version 2 stores the fingerprint, so a loader checks a tracker against the model without hashing it.
TEST(ModelFile, TheStoredFingerprintIsTheModelsAndVersionOneFilesStillRead) {
  const FaceModel model = TinyFaceModel();
  const auto bytes = EncodeFaceModel(model);
  uint64_t fingerprint = 0;
  const FaceModel back = DecodeFaceModel(bytes, "tiny.gfm", &fingerprint);
  EXPECT_EQ(fingerprint, model.Fingerprint());
  EXPECT_EQ(fingerprint, back.Fingerprint());

  // A version-1 file (no FPRT section) reads the same model, and the fingerprint is computed.
  Container old = DecodeContainer(bytes, kFaceModelMagic, 1, kFaceModelVersion, "tiny");
  ASSERT_EQ(old.sections.back().tag, "FPRT");
  old.sections.pop_back();
  old.version = 1;
  uint64_t computed = 0;
  ExpectSameModel(DecodeFaceModel(EncodeContainer(old), "v1.gfm", &computed), model);
  EXPECT_EQ(computed, model.Fingerprint());

  // A version-2 file without it, or with a cut one, is refused naming the section.
  Container cut = DecodeContainer(bytes, kFaceModelMagic, 1, kFaceModelVersion, "tiny");
  cut.sections.back().bytes.resize(4);
  EXPECT_NE(
      testing::ErrorMessageOf([&] { DecodeFaceModel(EncodeContainer(cut), "cut.gfm"); }).find("cut.gfm section FPRT"),
      std::string::npos);
  cut.sections.pop_back();
  EXPECT_NE(testing::ErrorMessageOf([&] {
              DecodeFaceModel(EncodeContainer(cut), "cut.gfm");
            }).find("required section 'FPRT' is missing"),
            std::string::npos);
}

TEST(ModelFile, TinyModelRoundTripsExactly) {
  const FaceModel model = TinyFaceModel();
  const auto bytes = EncodeFaceModel(model);
  const FaceModel back = DecodeFaceModel(bytes, "tiny.gfm");
  ExpectSameModel(model, back);
  EXPECT_EQ(EncodeFaceModel(back), bytes);
  const auto dir = testing::ScratchDir("model_file");
  WriteFaceModel(dir / "tiny.gfm", model);
  EXPECT_EQ(ReadFileBytes(dir / "tiny.gfm"), bytes);
  ExpectSameModel(ReadFaceModel(dir / "tiny.gfm"), model);
}

TEST(ModelFile, IctModelRoundTripsExactly) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const auto bytes = EncodeFaceModel(model);
  const FaceModel back = DecodeFaceModel(bytes, "ict.gfm");
  ExpectSameModel(model, back);
  EXPECT_EQ(EncodeFaceModel(back), bytes);
}

double ThreadCpuMilliseconds() { return 1e3 * ThreadCpuSeconds(); }

TEST(ModelFile, LoadsFast) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const auto dir = testing::ScratchDir("model_file_speed");
  WriteFaceModel(dir / "ict.gfm", model);
  double best_wall_ms = 1e9, best_cpu_ms = 1e9;
  for (int i = 0; i < 3; ++i) {
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = ThreadCpuMilliseconds();
    const FaceModel loaded = ReadFaceModel(dir / "ict.gfm");
    best_cpu_ms = std::min(best_cpu_ms, ThreadCpuMilliseconds() - cpu_start);
    best_wall_ms = std::min(
        best_wall_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    EXPECT_EQ(loaded.num_vertices(), model.num_vertices());
  }
  std::printf("ReadFaceModel: %.1f ms CPU, %.1f ms wall for %.1f MB (best of 3)\n", best_cpu_ms, best_wall_ms,
              std::filesystem::file_size(dir / "ict.gfm") / 1e6);
  // The contract is well under 100 ms. CPU time is what the loader costs; wall time on a machine
  // shared by parallel builds can be several times that, so its bound is loose.
  EXPECT_LT(best_cpu_ms, 100.0);
  EXPECT_LT(best_wall_ms, 500.0);
}

TEST(ModelFile, EveryTruncationIsRejectedNamingTheFile) {
  const auto bytes = EncodeFaceModel(TinyFaceModel());
  for (size_t size = 0; size < bytes.size(); ++size) {
    try {
      DecodeFaceModel(std::span(bytes).first(size), "cut.gfm");
      ADD_FAILURE() << "truncation to " << size << " bytes accepted";
    } catch (const Error& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind("cut.gfm: ", 0), 0u) << message;
      EXPECT_TRUE(message.find("truncated") != std::string::npos ||
                  message.find("not a gombf file") != std::string::npos)
          << message;
    }
  }
}

TEST(ModelFile, EveryBitFlipIsRejectedNamingTheFile) {
  auto bytes = EncodeFaceModel(TinyFaceModel());
  for (size_t i = 0; i < bytes.size(); ++i) {
    for (uint8_t bit : {0x01, 0x80}) {
      bytes[i] ^= bit;
      try {
        DecodeFaceModel(bytes, "flipped.gfm");
        ADD_FAILURE() << "flip at byte " << i << " accepted";
      } catch (const Error& e) {
        const std::string message = e.what();
        EXPECT_EQ(message.rfind("flipped.gfm: ", 0), 0u) << message;
        EXPECT_TRUE(message.find("checksum") != std::string::npos || message.find("magic") != std::string::npos)
            << message;
      }
      bytes[i] ^= bit;
    }
  }
}

// Structurally wrong content behind a valid checksum (what a buggy writer would produce) is caught
// by the section checks and by FaceModel::Validate, naming the file.
TEST(ModelFile, InconsistentContentIsRejected) {
  const auto good = EncodeFaceModel(TinyFaceModel());
  auto decode_error = [](const Container& container) -> std::string {
    try {
      DecodeFaceModel(EncodeContainer(container), "bad.gfm");
    } catch (const Error& e) {
      return e.what();
    }
    return "accepted";
  };
  auto replace = [](Container& container, const std::string& tag, ByteWriter&& writer) {
    for (auto& section : container.sections)
      if (section.tag == tag) section.bytes = std::move(writer.bytes());
  };
  Container container = DecodeContainer(good, kFaceModelMagic, 1, kFaceModelVersion, "tiny");
  {
    ByteWriter w;
    std::vector<int32_t> ids(kNumLandmarks, 0);
    ids[5] = 4;
    w.PutVector(ids);
    replace(container, "LMKS", std::move(w));
  }
  EXPECT_NE(decode_error(container).find("bad.gfm: face model: landmark 6 has vertex id 4 outside [0, 4)"),
            std::string::npos)
      << decode_error(container);

  container = DecodeContainer(good, kFaceModelMagic, 1, kFaceModelVersion, "tiny");
  {
    ByteWriter w;
    w.PutMatrix(Eigen::Matrix3Xf::Zero(3, 5));  // 5 vertices where META says 4
    replace(container, "NEUT", std::move(w));
  }
  EXPECT_NE(decode_error(container).find("bad.gfm section NEUT: the neutral mesh has shape 3x5, expected 3x4"),
            std::string::npos)
      << decode_error(container);

  container = DecodeContainer(good, kFaceModelMagic, 1, kFaceModelVersion, "tiny");
  container.sections.erase(container.sections.begin() + 2);
  EXPECT_NE(decode_error(container).find("bad.gfm: required section 'IDBS' is missing"), std::string::npos)
      << decode_error(container);

  container = DecodeContainer(good, kFaceModelMagic, 1, kFaceModelVersion, "tiny");
  container.version = kFaceModelVersion + 1;
  EXPECT_NE(
      decode_error(container).find(fmt::format("bad.gfm: format version {} is not supported", kFaceModelVersion + 1)),
      std::string::npos)
      << decode_error(container);

  // Writing validates first: a broken model never reaches a file.
  FaceModel model = TinyFaceModel();
  model.identity_basis(0, 0) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(EncodeFaceModel(model), Error);
}

// Issue 13 class 5: the values behind the shapes — a NaN or non-positive identity σ (the fit's prior divides
// by it), a NaN UV or basis entry — are refused naming the field, the index and the value.
TEST(ModelFile, NonFiniteOrNonPositiveValuesAreNamedWithTheirIndex) {
  const auto good = EncodeFaceModel(TinyFaceModel());
  const auto decode_error = [](const Container& container) {
    try {
      DecodeFaceModel(EncodeContainer(container), "bad.gfm");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const auto with_section = [&](const std::string& tag, ByteWriter&& writer) {
    Container container = DecodeContainer(good, kFaceModelMagic, 1, kFaceModelVersion, "tiny");
    for (auto& section : container.sections)
      if (section.tag == tag) section.bytes = std::move(writer.bytes());
    return container;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const auto& [sigma, shown] :
       std::vector<std::pair<float, std::string>>{{nan, "nan"}, {0.0f, "0"}, {-1.0f, "-1"}}) {
    ByteWriter w;
    w.PutVector(std::vector<float>{1.0f, sigma});
    EXPECT_EQ(decode_error(with_section("IDSD", std::move(w))),
              "bad.gfm: face model: identity_stddev[1] = " + shown + " is not a finite positive number");
  }
  {
    ByteWriter w;
    Eigen::Matrix2Xf uvs = Eigen::Matrix2Xf::Zero(2, 1);
    uvs(1, 0) = std::numeric_limits<float>::infinity();
    w.PutMatrix(uvs);
    EXPECT_EQ(decode_error(with_section("UVCO", std::move(w))), "bad.gfm: face model: uvs[1, 0] = inf is not finite");
  }
  {
    ByteWriter w;
    Eigen::MatrixXf basis = Eigen::MatrixXf::Constant(12, 2, 0.25f);
    basis(7, 1) = nan;
    w.PutMatrix(basis);
    EXPECT_EQ(decode_error(with_section("IDBS", std::move(w))),
              "bad.gfm: face model: identity_basis[7, 1] = nan is not finite");
  }
}

TEST(ModelFile, IdentityCoefficientsBeyondTenSigmaAreRefusedWithTheModel) {
  FaceModel model = TinyFaceModel();
  model.identity_stddev << 1.0f, 0.5f;
  EXPECT_EQ(testing::ErrorMessageOf([&] { CheckIdentityWithinModel(Eigen::Vector2d(9.5, -4.9), model, "s"); }),
            "(no error)");
  EXPECT_EQ(
      testing::ErrorMessageOf([&] { CheckIdentityWithinModel(Eigen::Vector2d(0, -5.5), model, "x.gds sample 3"); }),
      "x.gds sample 3: identity[1] = -5.5 is not in [-5, 5] (10 standard deviations of the model)");
  EXPECT_EQ(testing::ErrorMessageOf([&] { CheckIdentityWithinModel(Eigen::Vector3d(0, 0, 0), model, "s"); }),
            "s: 3 identity coefficients, the face model has 2");
}

TEST(ModelFile, MissingFileIsNamed) {
  try {
    ReadFaceModel("/nonexistent/face.gfm");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/face.gfm: face model file does not exist"), std::string::npos);
  }
}

}  // namespace
}  // namespace gombf
