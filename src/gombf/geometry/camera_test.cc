#include "gombf/geometry/camera.h"

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <fstream>
#include <utility>
#include <vector>

#include "error_message.h"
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
  expect_error(testing::ScratchDir("camera_missing") / "absent.yml", "camera calibration file does not exist");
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

// Issue 13 class 5: every value of a calibration against the --focal / --principal-point rules, named with
// the value and the range; a NaN distortion coefficient is refused (it used to make the coefficients' norm
// NaN and be dropped silently).
TEST(CameraSpec, CalibrationValuesOutsideTheOptionRangesAreRefused) {
  const auto calibration = [](const std::string& size, const std::string& matrix, const std::string& extra = "") {
    return "%YAML:1.0\n---\n" + size + "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ " +
           matrix + " ]\n" + extra;
  };
  const std::string vga = "image_width: 640\nimage_height: 480\n";
  const std::string good = "900., 0., 320., 0., 900., 240., 0., 0., 1.";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {calibration(vga, "0., 0., 320., 0., 0., 240., 0., 0., 1."), "camera_matrix fx = 0 is not in [1, 100000]"},
      {calibration(vga, "-900., 0., 320., 0., -900., 240., 0., 0., 1."),
       "camera_matrix fx = -900 is not in [1, 100000]"},
      {calibration(vga, "1e9, 0., 320., 0., 1e9, 240., 0., 0., 1."),
       "camera_matrix fx = 1000000000 is not in [1, 100000]"},
      {calibration(vga, ".nan, 0., 320., 0., 900., 240., 0., 0., 1."),
       "camera_matrix[0] = -nan is not a finite number"},
      {calibration(vga, "900., 0., 320., 0., 900., .inf, 0., 0., 1."), "camera_matrix[5] = inf is not a finite number"},
      {calibration(vga, "900., 0., 5000., 0., 900., 240., 0., 0., 1."), "camera_matrix cx = 5000 is not in [0, 640]"},
      {calibration(vga, "900., 0., 320., 0., 900., -10., 0., 0., 1."), "camera_matrix cy = -10 is not in [0, 480]"},
      {calibration("image_width: 0\nimage_height: 480\n", good), "image width = 0 is not in [1, 100000]"},
      {calibration("image_width: -640\nimage_height: 480\n", good), "image width = -640 is not in [1, 100000]"},
      {calibration("image_width: 640\nimage_height: 1e12\n", good),
       "image height = 1000000000000 is not in [1, 100000]"},
      {calibration("image_width: 640.5\nimage_height: 480\n", good), "image size 640.5x480 is not whole pixels"},
      {calibration("image_width: wide\nimage_height: 480\n", good), "image_width is not a number"},
      {calibration(vga, good,
                   "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                   "   data: [ .nan, 0., 0., 0., 0. ]\n"),
       "distortion_coefficients[0] = -nan is not a finite number"},
  };
  const auto dir = testing::ScratchDir("camera_ranges");
  for (const auto& [text, expected] : cases) {
    const auto path = dir / "bad.yml";
    { std::ofstream(path) << text; }
    EXPECT_EQ(ErrorMessageOf([&] { CameraSpec::FromCalibrationFile(path); }),
              "camera calibration " + path.string() + ": " + expected);
    EXPECT_EQ(ErrorMessageOf([&] { CameraSpec::FromCalibrationText(text, "t.yml"); }),
              "camera calibration t.yml: " + expected);
  }
}

// Issue 13 class 6: a calibration path that is not a readable file says so (not OpenCV's "can't open");
// a parse error names the file and OpenCV's reason without its source location.
TEST(CameraSpec, CalibrationPathsThatAreNotFilesAndParseErrorsSayWhy) {
  const auto dir = testing::ScratchDir("camera_paths");
  std::filesystem::create_directories(dir / "folder.yml");
  { std::ofstream(dir / "empty.yml"); }
  ASSERT_EQ(mkfifo((dir / "pipe.yml").c_str(), 0600), 0);
  const auto message = [](const std::filesystem::path& path) {
    return ErrorMessageOf([&] { CameraSpec::FromCalibrationFile(path); });
  };
  EXPECT_EQ(message(dir / "folder.yml"),
            (dir / "folder.yml").string() + ": camera calibration file is a directory, not a file");
  EXPECT_EQ(message(dir / "empty.yml"), (dir / "empty.yml").string() + ": camera calibration file is empty (0 bytes)");
  EXPECT_EQ(message(dir / "pipe.yml"),
            (dir / "pipe.yml").string() + ": camera calibration file is a named pipe (FIFO), not a regular file");
  EXPECT_EQ(message("/dev/null"), "/dev/null: camera calibration file is a character device, not a regular file");
  const std::string parse =
      ErrorMessageOf([] { CameraSpec::FromCalibrationText("%YAML:1.0\n---\nx: [ 1, 2\n", "broken.yml"); });
  EXPECT_EQ(parse.rfind("camera calibration broken.yml: not an OpenCV YAML/XML/JSON file (", 0), 0u) << parse;
  EXPECT_EQ(parse.find(" in function"), std::string::npos) << parse;
  EXPECT_EQ(parse.find(".cpp"), std::string::npos) << parse;
  // Found by calibration_fuzz: OpenCV's parser threw std::length_error here, which escaped as a raw
  // "basic_string::_M_create" naming no file.
  const std::string fuzzed = ErrorMessageOf([] {
    CameraSpec::FromCalibrationText(
        "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n "
        "  dt: d\n   data: [ 1000., 0., 320., 0., 1000., 240., 0., 0., 1. ]\ndistortion_coefficients: "
        "!!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n   :[ad  ta0.1, -0.05, 0., 0., 0. ]\n",
        "fuzzed.yml");
  });
  EXPECT_EQ(fuzzed.rfind("camera calibration fuzzed.yml: ", 0), 0u) << fuzzed;
  // Found by calibration_fuzz: OpenCV's XML parser dereferenced a null pointer on this cut declaration.
  const std::string xml("<?xml n=\r\r\r\r\r\r\r\r\"0.0\xfe\xff\xff\r\r\r\r\xff<opencv\r\r\r\r_storage >4ima", 53);
  EXPECT_EQ(
      ErrorMessageOf([&] { CameraSpec::FromCalibrationText(xml, "x.xml"); }),
      "camera calibration x.xml: not an OpenCV YAML/XML/JSON file (byte 20 is 0xfe: calibration files are ASCII text)");
  EXPECT_EQ(ErrorMessageOf([] { CameraSpec::FromCalibrationText("<?xml version=\"1.0\"\n<opencv_storage>", "y.xml"); }),
            "camera calibration y.xml: not an OpenCV XML file (the <?xml declaration is not closed by ?>)");
  EXPECT_EQ(
      ErrorMessageOf([] { CameraSpec::FromCalibrationText("%YAML:1.0\n n:e\n<sv-\n ", "loop3.yml"); }),
      "camera calibration loop3.yml: not an OpenCV YAML file (line 3 starts with '<', which OpenCV never writes)");
  // Found by calibration_fuzz: OpenCV's XML parser dereferenced null on a tag cut off at the end.
  EXPECT_EQ(ErrorMessageOf([] { CameraSpec::FromCalibrationText("<?xml n=\"0.0\"?>\n<opencv_stoxml n=", "cut.xml"); }),
            "camera calibration cut.xml: not an OpenCV XML file (the tag at byte 16 is not closed by >)");
  EXPECT_EQ(ErrorMessageOf(
                [] { CameraSpec::FromCalibrationText("<?xml version=\"1.0\"?>\n<opencv_storage>\n", "open.xml"); }),
            "camera calibration open.xml: not an OpenCV XML file (it does not end with </opencv_storage>)");
  // Found by calibration_fuzz: "rows: ~5" made OpenCV allocate a matrix of billions of elements.
  const std::string huge =
      "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n"
      "   dt: d\n   data: [ 1000., 0., 320., 0., 1000., 240., 0., 0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n"
      "   rows: ~5\n   cols: 1\n   dt: d\n   data: [ 0.1, -0.05, 0., 0., 0. ]\n";
  EXPECT_EQ(ErrorMessageOf([&] { CameraSpec::FromCalibrationText(huge, "huge.yml"); }),
            "camera calibration huge.yml: distortion_coefficients rows is not a whole number in [1, 14]");
  std::string big_k = huge;
  big_k.replace(big_k.find("rows: 3"), 7, "rows: 300000");
  EXPECT_EQ(ErrorMessageOf([&] { CameraSpec::FromCalibrationText(big_k, "big.yml"); }),
            "camera calibration big.yml: camera_matrix rows is not a whole number in [1, 3]");
  // Found by calibration_fuzz: OpenCV's YAML parser never returned on these keyless entries.
  EXPECT_EQ(ErrorMessageOf([] { CameraSpec::FromCalibrationText("%YAML:1.0\n s: 3\n: !-\n\n", "loop.yml"); }),
            "camera calibration loop.yml: not an OpenCV YAML file (line 3 is an entry without a key)");
  EXPECT_EQ(ErrorMessageOf([] { CameraSpec::FromCalibrationText("%YAML:1.0\nrows: 3\n   : !-mx\n\n", "loop2.yml"); }),
            "camera calibration loop2.yml: not an OpenCV YAML file (line 3 is an entry without a key)");
  EXPECT_EQ(ErrorMessageOf([] { CameraSpec::FromCalibrationText(std::string("%YAML:1.0\n\0x", 12), "nul.yml"); }),
            "camera calibration nul.yml: not an OpenCV YAML/XML/JSON file (it holds binary data)");
}

}  // namespace
}  // namespace gombf
