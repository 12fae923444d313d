// libFuzzer target for OpenCV calibration files (CameraSpec::FromCalibrationText, the parser behind
// --calibration): any text must either give a camera that passes CameraSpec::Validate with values in the
// options' ranges, or fail with gombf::Error — never crash, hang or let an OpenCV exception escape.
//
// `calibration_fuzz --make-corpus=DIR` writes the same calibration as YAML, XML and JSON, with and
// without distortion.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "fuzz_support.h"
#include "gombf/core/error.h"
#include "gombf/core/value_ranges.h"
#include "gombf/geometry/camera.h"

namespace {

void WriteText(const std::filesystem::path& path, std::string_view text) { gombf::WriteTextFileAtomically(path, text); }

void WriteSeeds(const std::filesystem::path& dir) {
  WriteText(dir / "camera.yml",
            "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n"
            "   cols: 3\n   dt: d\n   data: [ 1000., 0., 320., 0., 1000., 240., 0., 0., 1. ]\n"
            "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
            "   data: [ 0.1, -0.05, 0., 0., 0. ]\n");
  WriteText(dir / "camera.xml",
            "<?xml version=\"1.0\"?>\n<opencv_storage>\n<imageSize>640 480</imageSize>\n"
            "<cameraMatrix type_id=\"opencv-matrix\"><rows>3</rows><cols>3</cols><dt>d</dt>\n"
            "<data>900. 0. 300. 0. 905. 250. 0. 0. 1.</data></cameraMatrix>\n</opencv_storage>\n");
  WriteText(
      dir / "camera.json",
      "{\n  \"image_width\": 1280,\n  \"image_height\": 720,\n  \"camera_matrix\": {\"type_id\": \"opencv-matrix\", "
      "\"rows\": 3, \"cols\": 3, \"dt\": \"d\",\n  \"data\": [1400.0, 0.0, 640.0, 0.0, 1400.0, 360.0, 0.0, 0.0, "
      "1.0]},\n"
      "  \"distCoeffs\": {\"type_id\": \"opencv-matrix\", \"rows\": 1, \"cols\": 4, \"dt\": \"d\", \"data\": [0.0, "
      "0.0, 0.0, 0.0]}\n}\n");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  gombf::fuzz::MakeCorpusIfAsked(argc, argv, WriteSeeds);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  gombf::CameraSpec spec;
  try {
    spec = gombf::CameraSpec::FromCalibrationText(text, "fuzz.yml");
  } catch (const gombf::Error&) {
    return 0;
  }
  // Accepted: every value is one the command line would accept too.
  if (!gombf::kFocalLengthPxRange.Contains(*spec.focal_length_px)) std::abort();
  if (spec.reference_width < 1 || spec.reference_height < 1) std::abort();
  if (!spec.principal_point_px->allFinite()) std::abort();
  for (double k : spec.distortion_coefficients)
    if (!std::isfinite(k)) std::abort();
  return 0;
}
