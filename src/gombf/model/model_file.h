// The .gfm face-model file: a versioned gombf container (core/binary_file.h), magic "GOMBFGFM".
// Sections and their contents are documented in ARCHITECTURE.md.
#pragma once

#include <filesystem>

#include "gombf/model/face_model.h"

namespace gombf {

inline constexpr char kFaceModelMagic[] = "GOMBFGFM";
// Version 2 adds section FPRT (the model's fingerprint, so that a loader need not hash 42 MB to check a
// tracker against it); version 1 files are still read.
inline constexpr uint32_t kFaceModelVersion = 2;

void WriteFaceModel(const std::filesystem::path& path, const FaceModel& model);
// `fingerprint`, when given, receives FaceModel::Fingerprint() of the model read: the stored value
// (version 2, covered by the file's checksum like every section) or, for a version-1 file, computed.
FaceModel ReadFaceModel(const std::filesystem::path& path, uint64_t* fingerprint = nullptr);
// In-memory forms, for tests and fuzzing.
std::vector<uint8_t> EncodeFaceModel(const FaceModel& model);
FaceModel DecodeFaceModel(std::span<const uint8_t> bytes, const std::string& name_for_errors,
                          uint64_t* fingerprint = nullptr);

}  // namespace gombf
