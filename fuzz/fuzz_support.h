// Shared by the libFuzzer targets: the `--make-corpus=DIR` flag (write seed files and exit) and the
// container-checksum repair that lets mutations reach the section parsers behind the CRC.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "gombf/core/binary_file.h"

namespace gombf::fuzz {

// Handles --make-corpus=DIR in LLVMFuzzerInitialize: calls write_seeds(DIR) and exits.
inline void MakeCorpusIfAsked(int* argc, char*** argv,
                              const std::function<void(const std::filesystem::path&)>& write_seeds) {
  const std::string flag = "--make-corpus=";
  for (int i = 1; i < *argc; ++i) {
    if (std::strncmp((*argv)[i], flag.c_str(), flag.size()) == 0) {
      const std::filesystem::path dir = (*argv)[i] + flag.size();
      std::filesystem::create_directories(dir);
      write_seeds(dir);
      std::exit(0);
    }
  }
}

// The input with its last four bytes replaced by the CRC-32 of the rest (a gombf container's trailer),
// so most mutations pass the checksum and exercise the parsing behind it.
inline std::vector<uint8_t> WithFixedCrc(std::span<const uint8_t> bytes) {
  std::vector<uint8_t> fixed(bytes.begin(), bytes.end());
  if (fixed.size() < 4) return fixed;
  const uint32_t crc = Crc32(std::span(fixed).first(fixed.size() - 4));
  std::memcpy(fixed.data() + fixed.size() - 4, &crc, 4);
  return fixed;
}

// Seeds: the valid file, a cut copy and a copy with one flipped bit.
inline void WriteDamagedVariants(const std::filesystem::path& dir, const std::string& stem,
                                 const std::string& extension, const std::vector<uint8_t>& valid) {
  WriteFileAtomically(dir / (stem + extension), valid);
  WriteFileAtomically(dir / (stem + "-cut" + extension), std::span(valid).first(valid.size() / 2));
  std::vector<uint8_t> flipped = valid;
  flipped[flipped.size() / 3] ^= 0x04;
  WriteFileAtomically(dir / (stem + "-flipped" + extension), flipped);
}

}  // namespace gombf::fuzz
