// libFuzzer target for the .gfm face-model decoder: any input must either decode to a model that
// passes FaceModel::Validate and re-encodes to a file that decodes identically, or fail with
// gombf::Error — never crash, hang, over-allocate or read out of bounds.
//
// The container's CRC would stop almost every mutation at the checksum, so each input is decoded
// twice: as is, and with its last four bytes replaced by the correct CRC so the section parsing
// behind the checksum gets exercised too.
//
// `model_file_fuzz --make-corpus=DIR` writes seed files (a tiny valid .gfm and cut/damaged variants)
// and exits; scripts/fuzz.sh uses it.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/model/model_file.h"
#include "testing/stand_in_face_models.h"

namespace {

void DecodeMustNotCrash(std::span<const uint8_t> bytes) {
  gombf::FaceModel model;
  try {
    model = gombf::DecodeFaceModel(bytes, "fuzz.gfm");
  } catch (const gombf::Error&) {
    return;
  }
  // Accepted input: it is a consistent model and survives a round trip.
  const std::vector<uint8_t> encoded = gombf::EncodeFaceModel(model);
  const gombf::FaceModel again = gombf::DecodeFaceModel(encoded, "round trip");
  if (gombf::EncodeFaceModel(again) != encoded) std::abort();
}

void WriteSeeds(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const std::vector<uint8_t> valid = gombf::EncodeFaceModel(gombf::testing::TinyFaceModel());
  gombf::WriteFileAtomically(dir / "tiny.gfm", valid);
  gombf::WriteFileAtomically(dir / "cut.gfm", std::span(valid).first(valid.size() / 2));
  std::vector<uint8_t> flipped = valid;
  flipped[flipped.size() / 3] ^= 0x04;
  gombf::WriteFileAtomically(dir / "flipped.gfm", flipped);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  const std::string flag = "--make-corpus=";
  for (int i = 1; i < *argc; ++i) {
    if (std::strncmp((*argv)[i], flag.c_str(), flag.size()) == 0) {
      WriteSeeds((*argv)[i] + flag.size());
      std::exit(0);
    }
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const uint8_t> bytes(data, size);
  DecodeMustNotCrash(bytes);
  if (size >= 4) {
    std::vector<uint8_t> fixed(data, data + size);
    const uint32_t crc = gombf::Crc32(std::span(fixed).first(size - 4));
    std::memcpy(fixed.data() + size - 4, &crc, 4);
    DecodeMustNotCrash(fixed);
  }
  return 0;
}
