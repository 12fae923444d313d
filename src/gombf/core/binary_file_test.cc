#include "gombf/core/binary_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "test_support.h"

namespace gombf {
namespace {

Container MakeContainer() {
  Container container{.magic = "GOMBFTST", .version = 3, .sections = {}};
  ByteWriter writer;
  writer.Put<int32_t>(-7);
  writer.PutString("hello");
  Eigen::MatrixXf matrix(2, 3);
  matrix << 1, 2, 3, 4, 5, 6;
  writer.PutMatrix(matrix);
  writer.PutVector(std::vector<uint16_t>{1, 2, 65535});
  container.sections.push_back({"DATA", writer.bytes()});
  container.sections.push_back({"EMPT", {}});
  return container;
}

TEST(BinaryFile, RoundTripIsExact) {
  const auto bytes = EncodeContainer(MakeContainer());
  const Container back = DecodeContainer(bytes, "GOMBFTST", 1, 3, "memory");
  EXPECT_EQ(back.version, 3u);
  ASSERT_EQ(back.sections.size(), 2u);
  ByteReader reader(back.Section("DATA", "memory").bytes, "DATA");
  EXPECT_EQ(reader.Get<int32_t>(), -7);
  EXPECT_EQ(reader.GetString(), "hello");
  const Eigen::MatrixXf matrix = reader.GetMatrix<float>(2, 3, "matrix");
  EXPECT_EQ(matrix(1, 2), 6.0f);
  EXPECT_EQ(reader.GetVector<uint16_t>(), (std::vector<uint16_t>{1, 2, 65535}));
  EXPECT_TRUE(reader.AtEnd());
  EXPECT_EQ(EncodeContainer(back), bytes);
}

TEST(BinaryFile, RejectsEveryTruncation) {
  const auto bytes = EncodeContainer(MakeContainer());
  for (size_t size = 0; size < bytes.size(); ++size) {
    EXPECT_THROW(DecodeContainer(std::span(bytes).first(size), "GOMBFTST", 1, 3, "cut"), Error) << size;
  }
}

TEST(BinaryFile, RejectsEveryBitFlipWithChecksumMessage) {
  auto bytes = EncodeContainer(MakeContainer());
  for (size_t i = 8; i < bytes.size(); ++i) {
    bytes[i] ^= 0x10;
    try {
      DecodeContainer(bytes, "GOMBFTST", 1, 3, "flipped.bin");
      ADD_FAILURE() << "flip at " << i << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("flipped.bin"), std::string::npos);
    }
    bytes[i] ^= 0x10;
  }
}

TEST(BinaryFile, WrongMagicAndVersionAreNamed) {
  const auto bytes = EncodeContainer(MakeContainer());
  try {
    DecodeContainer(bytes, "GOMBFGFM", 1, 3, "x.gfm");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("magic"), std::string::npos);
  }
  try {
    DecodeContainer(bytes, "GOMBFTST", 1, 2, "x.tst");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("version 3"), std::string::npos);
  }
}

// Found by training_set_fuzz under UBSan: an empty array or matrix was read with memcpy from a null
// data() (undefined behaviour even for 0 bytes). Reading them back must work and be empty.
TEST(BinaryFile, EmptyArraysAndMatricesReadBack) {
  ByteWriter writer;
  writer.PutVector(std::vector<double>{});
  writer.PutMatrix(Eigen::MatrixXf(0, 7));
  writer.PutVector(std::vector<uint16_t>{});
  ByteReader reader(writer.bytes(), "empty");
  EXPECT_TRUE(reader.GetVector<double>().empty());
  const Eigen::MatrixXf matrix = reader.GetMatrix<float>();
  EXPECT_EQ(matrix.rows(), 0);
  EXPECT_EQ(matrix.cols(), 7);
  EXPECT_TRUE(reader.GetVector<uint16_t>().empty());
  EXPECT_TRUE(reader.AtEnd());
}

TEST(BinaryFile, AtomicWriteLeavesNoPartialFile) {
  const auto dir = testing::ScratchDir("binary_file");
  WriteContainer(dir / "a.tst", MakeContainer());
  EXPECT_TRUE(std::filesystem::exists(dir / "a.tst"));
  EXPECT_FALSE(std::filesystem::exists(dir / ("a.tst.partial." + std::to_string(getpid()))));
  EXPECT_EQ(ReadContainer(dir / "a.tst", "GOMBFTST", 3, 3).sections.size(), 2u);
  EXPECT_THROW(ReadContainer(dir / "missing.tst", "GOMBFTST", 3, 3), Error);
}

}  // namespace
}  // namespace gombf
