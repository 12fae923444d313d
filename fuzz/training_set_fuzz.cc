// libFuzzer target for the .gds training-set decoder: any input must either decode to a set that passes
// the reader's validation and survives an encode/decode round trip byte for byte, or fail with
// gombf::Error — never crash, hang, over-allocate or read out of bounds. Each input is decoded as is
// and with its container CRC repaired (fuzz_support.h).
//
// `training_set_fuzz --make-corpus=DIR` writes a small hand-made valid set (two samples, version 2)
// and cut and bit-flipped copies.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_support.h"
#include "gombf/core/error.h"
#include "gombf/io/detail/training_set_codec.h"
#include "gombf/io/training_set.h"

namespace {

const std::filesystem::path kFolder = "/fuzz";

void DecodeMustNotCrash(std::span<const uint8_t> bytes) {
  gombf::TrainingSet set;
  try {
    set = gombf::detail::DecodeTrainingSet(bytes, kFolder, "fuzz.gds");
  } catch (const gombf::Error&) {
    return;
  }
  const std::vector<uint8_t> encoded = gombf::detail::EncodeTrainingSet(set, kFolder);
  const gombf::TrainingSet again = gombf::detail::DecodeTrainingSet(encoded, kFolder, "round trip");
  if (gombf::detail::EncodeTrainingSet(again, kFolder) != encoded) std::abort();
}

void WriteSeeds(const std::filesystem::path& dir) {
  gombf::TrainingSet set;
  set.model_fingerprint = 0x1234;
  set.expression_names = {"jawOpen", "mouthSmile"};
  for (int i = 0; i < 2; ++i) {
    gombf::TrainingSample s;
    s.image = kFolder / ("image" + std::to_string(i) + ".png");
    s.camera = {.focal_length_px = 1000, .cx = 320, .cy = 240, .width = 640, .height = 480};
    s.identity = Eigen::VectorXd::Constant(2, 0.5 * i);
    s.expression = Eigen::VectorXd::Constant(2, 0.25);
    s.rotation = {.yaw = 0.1, .pitch = -0.2, .roll = 0.05};
    s.translation_cm = Eigen::Vector3d(1, 2, 60);
    s.displacement_px.setConstant(0.5);
    for (int p = 0; p < gombf::kNumLandmarks; ++p) s.landmarks_px.col(p) = Eigen::Vector2d(200 + 3 * p, 150 + 2 * p);
    s.fit_residual = 0.01;
    s.source = i == 0 ? "helen" : "synth-phong";
    s.pixel_origin = i == 0 ? 1 : 0;
    s.mirrored = i == 1;
    s.image_scale = i == 1 ? 0.5 : 1;
    set.samples.push_back(s);
  }
  gombf::fuzz::WriteDamagedVariants(dir, "two", ".gds", gombf::detail::EncodeTrainingSet(set, kFolder));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  gombf::fuzz::MakeCorpusIfAsked(argc, argv, WriteSeeds);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const uint8_t> bytes(data, size);
  DecodeMustNotCrash(bytes);
  if (size >= 4) DecodeMustNotCrash(gombf::fuzz::WithFixedCrc(bytes));
  return 0;
}
