#include "gombf/geometry/camera.h"

#include <gtest/gtest.h>

#include <fstream>

#include "error_message.h"
#include "gombf/geometry/sample_camera.h"
#include "test_support.h"

namespace gombf {
namespace {

using testing::ErrorMessageOf;

TEST(PinholeCamera, DefaultScalesTheFocalLengthWithTheWidth) {
  const PinholeCamera vga = PinholeCamera::Default(640, 480);
  EXPECT_DOUBLE_EQ(vga.focal_length_px, 1000.0);
  EXPECT_DOUBLE_EQ(vga.cx, 320.0);
  EXPECT_DOUBLE_EQ(vga.cy, 240.0);
  const PinholeCamera hd = PinholeCamera::Default(1280, 720);
  EXPECT_DOUBLE_EQ(hd.focal_length_px, 2000.0);
  EXPECT_DOUBLE_EQ(hd.cx, 640.0);
  EXPECT_DOUBLE_EQ(hd.cy, 360.0);
  // K's known layout: a point on the optical axis lands on the principal point.
  EXPECT_TRUE(hd.Project(Eigen::Vector3d(0, 0, 50)).isApprox(Eigen::Vector2d(640, 360)));
  EXPECT_DOUBLE_EQ(hd.IntrinsicMatrix()(0, 2), 640.0);
}

TEST(SampleCamera, RoundTripsThroughATrainingSample) {
  const PinholeCamera camera{.focal_length_px = 812.5, .cx = 301.25, .cy = 255.5, .width = 600, .height = 500};
  TrainingSample sample;
  SetSampleCamera(camera, sample);
  EXPECT_EQ(sample.focal_length_px, 812.5);
  EXPECT_EQ(sample.width, 600);
  const PinholeCamera back = SampleCamera(sample);
  EXPECT_EQ(back.focal_length_px, camera.focal_length_px);
  EXPECT_EQ(back.cx, camera.cx);
  EXPECT_EQ(back.cy, camera.cy);
  EXPECT_EQ(back.width, camera.width);
  EXPECT_EQ(back.height, camera.height);
}

TEST(CameraSpec, UnsetIsTheDefaultCamera) {
  const CameraSpec spec;
  EXPECT_TRUE(spec.is_default());
  const PinholeCamera camera = spec.ForImage(800, 600);
  const PinholeCamera expected = PinholeCamera::Default(800, 600);
  EXPECT_DOUBLE_EQ(camera.focal_length_px, expected.focal_length_px);
  EXPECT_DOUBLE_EQ(camera.cx, expected.cx);
  EXPECT_DOUBLE_EQ(camera.cy, expected.cy);
}

TEST(CameraSpec, GivenValuesReplaceOnlyWhatIsGiven) {
  CameraSpec focal_only;
  focal_only.focal_length_px = 700.0;
  const PinholeCamera a = focal_only.ForImage(640, 480);
  EXPECT_DOUBLE_EQ(a.focal_length_px, 700.0);
  EXPECT_DOUBLE_EQ(a.cx, 320.0);  // still the image centre
  EXPECT_DOUBLE_EQ(a.cy, 240.0);

  CameraSpec centre_only;
  centre_only.principal_point_px = Eigen::Vector2d(300, 250);
  const PinholeCamera b = centre_only.ForImage(640, 480);
  EXPECT_DOUBLE_EQ(b.focal_length_px, 1000.0);
  EXPECT_DOUBLE_EQ(b.cx, 300.0);
  EXPECT_DOUBLE_EQ(b.cy, 250.0);
}

TEST(CameraSpec, CalibratedValuesScaleWithTheImages) {
  CameraSpec spec;
  spec.focal_length_px = 1400.0;
  spec.principal_point_px = Eigen::Vector2d(650, 350);
  spec.reference_width = 1280;
  spec.reference_height = 720;
  const PinholeCamera half = spec.ForImage(640, 360);
  EXPECT_DOUBLE_EQ(half.focal_length_px, 700.0);
  EXPECT_DOUBLE_EQ(half.cx, 325.0);
  EXPECT_DOUBLE_EQ(half.cy, 175.0);
  EXPECT_EQ(half.width, 640);
  EXPECT_EQ(half.height, 360);
  EXPECT_NE(ErrorMessageOf([&] { spec.ForImage(640, 480); }).find("another aspect ratio"), std::string::npos);
}

TEST(CameraSpec, BadValuesAreRejectedNamingTheSource) {
  CameraSpec spec;
  spec.source = "--focal -3";
  spec.focal_length_px = -3.0;
  const std::string message = ErrorMessageOf([&] { spec.Validate(); });
  EXPECT_NE(message.find("--focal -3"), std::string::npos) << message;
  EXPECT_NE(message.find("must be positive"), std::string::npos) << message;

  CameraSpec nan_centre;
  nan_centre.principal_point_px = Eigen::Vector2d(NAN, 2);
  EXPECT_NE(ErrorMessageOf([&] { nan_centre.ForImage(640, 480); }).find("must be finite"), std::string::npos);

  CameraSpec half_size;
  half_size.reference_width = 640;
  EXPECT_NE(ErrorMessageOf([&] { half_size.Validate(); }).find("give both or neither"), std::string::npos);
}

std::filesystem::path WriteFile(const std::string& name, const std::string& text) {
  const std::filesystem::path path = testing::ScratchDir("camera_calibration") / name;
  std::ofstream(path) << text;
  return path;
}

TEST(CameraSpec, ReadsAnOpenCvCalibrationFile) {
  // The layout of OpenCV's calibration sample (samples/cpp/calibration.cpp).
  const auto path = WriteFile("webcam.yml", R"(%YAML:1.0
---
image_width: 1280
image_height: 720
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1010., 0., 642.5, 0., 990., 361., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
)");
  const CameraSpec spec = CameraSpec::FromCalibrationFile(path);
  EXPECT_EQ(spec.source, "webcam.yml");
  EXPECT_FALSE(spec.has_distortion());  // all-zero coefficients
  ASSERT_TRUE(spec.focal_length_px.has_value());
  EXPECT_DOUBLE_EQ(*spec.focal_length_px, 1000.0);  // fx and fy averaged
  EXPECT_EQ(spec.reference_width, 1280);
  EXPECT_EQ(spec.reference_height, 720);
  const PinholeCamera camera = spec.ForImage(640, 360);
  EXPECT_DOUBLE_EQ(camera.focal_length_px, 500.0);
  EXPECT_DOUBLE_EQ(camera.cx, 321.25);
  EXPECT_DOUBLE_EQ(camera.cy, 180.5);

  // OpenCV's other spelling (cameraMatrix + imageSize), as JSON.
  const auto json = WriteFile("other.json", R"({
  "imageSize": [640, 480],
  "cameraMatrix": {"type_id": "opencv-matrix", "rows": 3, "cols": 3, "dt": "d",
                   "data": [800.0, 0.0, 330.0, 0.0, 800.0, 230.0, 0.0, 0.0, 1.0]}
})");
  const CameraSpec other = CameraSpec::FromCalibrationFile(json);
  EXPECT_FALSE(other.has_distortion());  // none given
  const PinholeCamera vga = other.ForImage(640, 480);
  EXPECT_DOUBLE_EQ(vga.focal_length_px, 800.0);
  EXPECT_DOUBLE_EQ(vga.cx, 330.0);
  EXPECT_DOUBLE_EQ(vga.cy, 230.0);
}

TEST(CameraSpec, KeepsTheLensDistortionOfACalibration) {
  const std::string matrix = R"(camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 600., 0., 320., 0., 600., 240., 0., 0., 1. ]
)";
  const auto lens = WriteFile("lens.yml", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n" + matrix +
                                              "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n"
                                              "   dt: d\n   data: [ -0.25, 0.08, 0.001, -0.002, 0.01 ]\n");
  const CameraSpec spec = CameraSpec::FromCalibrationFile(lens);
  ASSERT_TRUE(spec.has_distortion());
  EXPECT_EQ(spec.distortion_coefficients, (std::vector<double>{-0.25, 0.08, 0.001, -0.002, 0.01}));
  const auto odd = WriteFile("odd.yml", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n" + matrix +
                                            "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 3\n"
                                            "   dt: d\n   data: [ -0.25, 0.08, 0.001 ]\n");
  const std::string message = ErrorMessageOf([&] { CameraSpec::FromCalibrationFile(odd); });
  EXPECT_NE(message.find("odd.yml: 3 distortion coefficients"), std::string::npos) << message;
}

TEST(CameraSpec, BadCalibrationFilesAreRejectedNamingTheFileAndTheReason) {
  const auto expect_error = [](const std::filesystem::path& path, const std::string& reason) {
    const std::string message = ErrorMessageOf([&] { CameraSpec::FromCalibrationFile(path); });
    EXPECT_NE(message.find(path.filename().string()), std::string::npos) << message;
    EXPECT_NE(message.find(reason), std::string::npos) << message;
  };
  expect_error(testing::ScratchDir("camera_missing") / "absent.yml", "no such file");
  expect_error(WriteFile("garbage.yml", "this is : not [ a calibration\n\x01\x02"), "not an OpenCV");
  expect_error(WriteFile("no_matrix.yml", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"),
               "no 3×3 camera_matrix");
  expect_error(WriteFile("no_size.yml", R"(%YAML:1.0
---
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 900., 0., 320., 0., 900., 240., 0., 0., 1. ]
)"),
               "no image size");
  expect_error(WriteFile("anamorphic.yml", R"(%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 900., 0., 320., 0., 600., 240., 0., 0., 1. ]
)"),
               "differ by more than 5%");
}

}  // namespace
}  // namespace gombf
