// libFuzzer target for the .gmbf tracker decoder: any input must either decode to a tracker that
// re-encodes to bytes decoding to the same bytes again, or fail with gombf::Error — never crash, hang,
// over-allocate or read out of bounds. Each input is decoded as is and with its container CRC repaired
// (fuzz_support.h); the per-stage CRCs inside STGS stay, as in a real file.
//
// `tracker_file_fuzz --make-corpus=DIR` trains a tiny two-stage tracker on procedural faces (a few
// seconds) and writes it with cut and bit-flipped copies.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_support.h"
#include "gombf/core/error.h"
#include "gombf/regression/cascade_trainer.h"
#include "testing/procedural_faces.h"
#include "gombf/regression/tracker_file.h"

namespace {

void DecodeMustNotCrash(std::span<const uint8_t> bytes) {
  gombf::TrainedTracker tracker;
  try {
    tracker = gombf::DecodeTrackerFile(bytes, "fuzz.gmbf");
  } catch (const gombf::Error&) {
    return;
  }
  const std::vector<uint8_t> encoded = gombf::EncodeTrackerFile(tracker);
  if (gombf::EncodeTrackerFile(gombf::DecodeTrackerFile(encoded, "round trip")) != encoded) std::abort();
}

void WriteSeeds(const std::filesystem::path& dir) {
  const gombf::FaceModel model = gombf::testing::ProceduralFaceModel();
  const gombf::testing::ProceduralSet train = gombf::testing::MakeProceduralSet(model, 12, 3, 64, 64, "seed");
  gombf::CascadeTrainerOptions options;
  options.cascade.stage.kind = gombf::RegressorKind::kGombf;
  options.cascade.stage.ferns_per_modality = 1;
  options.cascade.stage.ferns = 3;
  options.cascade.stage.depth = 2;
  options.cascade.stage.leaf_precision = gombf::LeafPrecision::kInt8;
  options.cascade.stages = 2;
  options.cascade.num_features = 12;
  options.cascade.random_expression_starts = 2;
  options.cascade.random_rotation_starts = 1;
  options.cascade.random_translation_starts = 1;
  options.cascade.threads = 1;
  const gombf::LabelledImages images{&train.set, train.grey};
  const gombf::TrainedTracker tracker = gombf::TrainCascade(model, images, nullptr, options);
  gombf::fuzz::WriteDamagedVariants(dir, "tiny", ".gmbf", gombf::EncodeTrackerFile(tracker));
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
