#include "gombf/io/aflw_mat.h"

#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "error_message.h"
#include "gombf/core/binary_file.h"
#include "gombf/io/image_io.h"
#include "test_support.h"

namespace gombf {
namespace {

TEST(AflwMat, LoadsTheSamplesWithPlausibleValues) {
  GOMBF_REQUIRE_SHARED(dir, "data/aflw2000-sample");
  int count = 0;
  for (const char* name : {"image00050", "image00081", "image00251", "image00430"}) {
    const AflwAnnotation a = ReadAflwMat(dir / (std::string(name) + ".mat"));
    ++count;
    EXPECT_EQ(a.image, dir / (std::string(name) + ".jpg"));
    EXPECT_EQ(a.pt2d.cols(), 21);
    EXPECT_EQ(a.shape_para.size(), kAflwShapeParameters);
    EXPECT_EQ(a.exp_para.size(), kAflwExpressionParameters);
    const cv::Mat image = ReadImage(a.image);
    EXPECT_EQ(image.cols, 450);
    EXPECT_EQ(image.rows, 450);
    const Landmarks2D points = a.Landmarks2DPx();
    EXPECT_GE(points.minCoeff(), 0.0) << name;
    EXPECT_LE(points.maxCoeff(), 450.0) << name;
    EXPECT_GT(OuterEyeCornerDistance(points), 20.0) << name;
    for (int i = 0; i < 3; ++i) EXPECT_LE(std::abs(a.pose_para(i)), std::numbers::pi) << name;
    EXPECT_GT(a.pose_para(6), 0.0) << "scale of " << name;
  }
  EXPECT_EQ(count, 4);
  // Values read with a separate matio program (Mat_VarReadNext over the file): pt3d_68 is single
  // precision, Pose_Para single, Shape_Para double.
  const AflwAnnotation a = ReadAflwMat(dir / "image00050.mat");
  EXPECT_NEAR(a.pt3d_68(0, 0), 125.848488, 1e-5);
  EXPECT_NEAR(a.pt3d_68(1, 0), 209.624084, 1e-5);
  EXPECT_NEAR(a.pt3d_68(2, 0), -83.308266, 1e-5);
  EXPECT_NEAR(a.pitch(), -0.081394, 1e-6);
  EXPECT_NEAR(a.yaw(), 0.016390, 1e-6);
  EXPECT_NEAR(a.roll(), 0.098361, 1e-6);
  EXPECT_NEAR(a.shape_para(0), -318203.0625, 1e-3);
  EXPECT_NEAR(a.exp_para(0), -1.495790, 1e-6);
  EXPECT_NEAR(a.pt2d(0, 0), 151.734574, 1e-6);
  // image00251 is a profile face (yaw about -55°).
  EXPECT_NEAR(ReadAflwMat(dir / "image00251.mat").yaw(), -0.954439, 1e-6);
}

// Writes a .mat holding the given double variables (rows × cols, zeros).
void WriteMat(const std::filesystem::path& path, const std::vector<std::tuple<const char*, size_t, size_t>>& vars) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  for (const auto& [name, rows, cols] : vars) {
    std::vector<double> data(rows * cols, 1.0);
    size_t dims[2] = {rows, cols};
    matvar_t* var = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data.data(), 0);
    Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE);
    Mat_VarFree(var);
  }
  Mat_Close(mat);
}

TEST(AflwMat, MissingOrMisShapedVariablesAreNamed) {
  const auto dir = testing::ScratchDir("aflw_mat_errors");
  WriteMat(dir / "good.mat",
           {{"pt3d_68", 3, 68}, {"pt2d", 2, 68}, {"Pose_Para", 1, 7}, {"Shape_Para", 199, 1}, {"Exp_Para", 1, 29}});
  const AflwAnnotation good = ReadAflwMat(dir / "good.mat");
  EXPECT_EQ(good.exp_para.size(), 29);  // a row vector is accepted
  EXPECT_EQ(good.pt2d.cols(), 68);      // 300W-3D style
  EXPECT_EQ(good.image, std::filesystem::path());

  WriteMat(dir / "missing.mat", {{"pt3d_68", 3, 68}, {"pt2d", 2, 21}, {"Pose_Para", 1, 7}, {"Shape_Para", 199, 1}});
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadAflwMat(dir / "missing.mat"); }),
            (dir / "missing.mat").string() + ": variable 'Exp_Para' is missing");
  WriteMat(dir / "shape.mat", {{"pt3d_68", 2, 68}});
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadAflwMat(dir / "shape.mat"); }),
            (dir / "shape.mat").string() + ": variable 'pt3d_68' is 2×68, expected 3×68");
  WriteMat(dir / "pose.mat", {{"pt3d_68", 3, 68}, {"pt2d", 2, 21}, {"Pose_Para", 1, 6}});
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadAflwMat(dir / "pose.mat"); }),
            (dir / "pose.mat").string() + ": variable 'Pose_Para' is 1×6, expected 1×7");
  WriteTextFileAtomically(dir / "text.mat",
                          "not a mat file at all, just some text that is long enough to pass as a header maybe");
  EXPECT_NE(testing::ErrorMessageOf([&] { ReadAflwMat(dir / "text.mat"); }).find("text.mat"), std::string::npos);
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadAflwMat(dir / "absent.mat"); }),
            (dir / "absent.mat").string() + ": .mat file does not exist");
}

// Found by aflw_mat_fuzz: matio trusted a matrix's declared dimensions (a 3 KB file made it allocate 3.7 GB).
// The structure is now walked before matio opens the file; a damaged size is named with its byte offset.
TEST(AflwMat, DeclaredSizesThatDoNotFitTheFileAreRefusedBeforeMatio) {
  const auto dir = testing::ScratchDir("aflw_mat_sizes");
  WriteMat(dir / "good.mat",
           {{"pt3d_68", 3, 68}, {"pt2d", 2, 21}, {"Pose_Para", 1, 7}, {"Shape_Para", 199, 1}, {"Exp_Para", 29, 1}});
  std::vector<uint8_t> bytes = ReadFileBytes(dir / "good.mat");
  // The first variable: tag at 128, array flags at 136, dimensions tag at 152, values 3 and 68 at 160.
  ASSERT_EQ(bytes[160], 3);
  ASSERT_EQ(bytes[164], 68);
  std::vector<uint8_t> huge = bytes;
  const int32_t big = 1000000000;
  std::memcpy(huge.data() + 164, &big, 4);
  WriteFileAtomically(dir / "huge.mat", huge);
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadAflwMat(dir / "huge.mat"); }),
            (dir / "huge.mat").string() +
                ": damaged .mat file (matrix at byte 136 declares 3000000000 values in 1688 bytes)");
  std::vector<uint8_t> negative = bytes;
  const int32_t minus = -5;
  std::memcpy(negative.data() + 160, &minus, 4);
  WriteFileAtomically(dir / "negative.mat", negative);
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadAflwMat(dir / "negative.mat"); }),
            (dir / "negative.mat").string() + ": damaged .mat file (matrix at byte 136: dimension 0 is -5)");
  std::vector<uint8_t> long_element = bytes;
  const uint32_t too_long = 1u << 30;
  std::memcpy(long_element.data() + 132, &too_long, 4);
  WriteFileAtomically(dir / "long.mat", long_element);
  EXPECT_NE(testing::ErrorMessageOf([&] {
              ReadAflwMat(dir / "long.mat");
            }).find("data element at byte 128 declares 1073741824 bytes"),
            std::string::npos);
  // The name's length (tag at 168: miINT8, 7 bytes "pt3d_68") declared as 842 MB: matio allocated it.
  std::vector<uint8_t> long_name = bytes;
  ASSERT_EQ(long_name[168], 1);
  ASSERT_EQ(long_name[172], 7);
  const uint32_t huge_name = 842676537;
  std::memcpy(long_name.data() + 172, &huge_name, 4);
  WriteFileAtomically(dir / "name.mat", long_name);
  EXPECT_NE(testing::ErrorMessageOf([&] {
              ReadAflwMat(dir / "name.mat");
            }).find("matrix sub-element at byte 168 declares 842676537 bytes"),
            std::string::npos)
      << testing::ErrorMessageOf([&] { ReadAflwMat(dir / "name.mat"); });
  // A small data element (type and size packed in one word) declaring more than its 4 bytes: a matrix
  // of 1683 bytes at byte 128 was walked past the end of a 138-byte file (aflw_mat_fuzz, ASan).
  std::vector<uint8_t> small = bytes;
  const uint32_t small_matrix = (1683u << 16) | 14u;
  std::memcpy(small.data() + 128, &small_matrix, 4);
  small.resize(138);
  WriteFileAtomically(dir / "small.mat", small);
  EXPECT_EQ(
      testing::ErrorMessageOf([&] { ReadAflwMat(dir / "small.mat"); }),
      (dir / "small.mat").string() +
          ": damaged .mat file (data element at byte 128: a small data element declares 1683 bytes, at most 4 fit)");
  std::vector<uint8_t> v73 = bytes;
  v73[125] = 0x02;
  v73[124] = 0x00;
  WriteFileAtomically(dir / "v73.mat", v73);
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadAflwMat(dir / "v73.mat"); }),
            (dir / "v73.mat").string() +
                ": MATLAB .mat version 0x0200 is not read (only MATLAB 5 files, version 0x0100; this is a version 7.3 "
                "(HDF5) file: save it with -v7)");
  EXPECT_EQ(ReadAflwMat(dir / "good.mat").pt3d_68.cols(), 68);
}

}  // namespace
}  // namespace gombf
