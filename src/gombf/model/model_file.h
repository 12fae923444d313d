// The .gfm face-model file: a versioned gombf container (core/binary_file.h), magic "GOMBFGFM".
// Sections and their contents are documented in ARCHITECTURE.md.
#pragma once

#include <filesystem>

#include "gombf/model/face_model.h"

namespace gombf {

inline constexpr char kFaceModelMagic[] = "GOMBFGFM";
inline constexpr uint32_t kFaceModelVersion = 1;

void WriteFaceModel(const std::filesystem::path& path, const FaceModel& model);
FaceModel ReadFaceModel(const std::filesystem::path& path);
// In-memory forms, for tests and fuzzing.
std::vector<uint8_t> EncodeFaceModel(const FaceModel& model);
FaceModel DecodeFaceModel(std::span<const uint8_t> bytes, const std::string& name_for_errors);

}  // namespace gombf
