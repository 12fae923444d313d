#include "gombf/io/face_folder.h"

#include <gtest/gtest.h>

#include "error_message.h"
#include "gombf/core/binary_file.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "test_support.h"

namespace gombf {
namespace {

TEST(FaceFolder, ListsNestedFoldersSortedAndReportsMissingPts) {
  const auto dir = testing::ScratchDir("face_folder_nested");
  const cv::Mat image(4, 4, CV_8UC3, cv::Scalar::all(0));
  const Landmarks2D points = Landmarks2D::Constant(2.5);
  for (const char* name : {"b/face2.png", "a/face1.jpg", "a/zz.JPG", "top.jpg", "b/c/deep.jpeg"})
    WriteImage(dir / name, image);
  for (const char* name : {"b/face2.pts", "a/face1.pts", "top.pts", "b/c/deep.pts", "orphan.pts"})
    WritePts(dir / name, points);
  WriteTextFileAtomically(dir / "a" / "readme.txt", "not a face");
  const FaceFolderListing listing = ListFaceFolder(dir);
  std::vector<std::string> names;
  for (const auto& face : listing.faces) {
    names.push_back(face.image.lexically_relative(dir).generic_string());
    EXPECT_EQ(face.pts.stem(), face.image.stem());
  }
  EXPECT_EQ(names, (std::vector<std::string>{"a/face1.jpg", "b/c/deep.jpeg", "b/face2.png", "top.jpg"}));
  ASSERT_EQ(listing.images_without_pts.size(), 1u);
  EXPECT_EQ(listing.images_without_pts[0], dir / "a" / "zz.JPG");
  const auto faces = LoadFaceAnnotations(listing);
  ASSERT_EQ(faces.size(), 4u);
  EXPECT_EQ(faces[2].landmarks_px, points);
  EXPECT_NE(testing::ErrorMessageOf([&] { ListFaceFolder(dir / "absent"); }).find("face folder does not exist"),
            std::string::npos);
}

TEST(FaceFolder, ListsTheAfwFaces) {
  GOMBF_REQUIRE_SHARED(dir, "data/faces/afw");
  const FaceFolderListing listing = ListFaceFolder(dir);
  EXPECT_EQ(listing.faces.size(), 337u);
  EXPECT_TRUE(listing.images_without_pts.empty());
  EXPECT_TRUE(std::is_sorted(listing.faces.begin(), listing.faces.end(), [](const auto& a, const auto& b) {
    return a.image.generic_string() < b.image.generic_string();
  }));
  const auto faces = LoadFaceAnnotations(listing);
  // Crops are 2× the landmark box and at most 384 px: every landmark lies inside its crop.
  for (size_t i = 0; i < faces.size(); i += 37) {
    const cv::Mat image = ReadImage(faces[i].image);
    EXPECT_LE(std::max(image.cols, image.rows), 384);
    EXPECT_GE(faces[i].landmarks_px.minCoeff(), -1.0) << faces[i].image;
    EXPECT_LE(faces[i].landmarks_px.row(0).maxCoeff(), image.cols + 1.0) << faces[i].image;
    EXPECT_LE(faces[i].landmarks_px.row(1).maxCoeff(), image.rows + 1.0) << faces[i].image;
    EXPECT_GT(OuterEyeCornerDistance(faces[i].landmarks_px), 10.0) << faces[i].image;
  }
}

}  // namespace
}  // namespace gombf
