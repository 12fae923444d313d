// The .gds encoder/decoder without the writer's validation, so tests can craft invalid files (a NaN,
// inconsistent sizes) and check that the reader rejects them. Use io/training_set.h everywhere else.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "gombf/io/training_set.h"

namespace gombf::detail {

// Image paths below `folder` are stored relative to it; others are stored absolute.
std::vector<uint8_t> EncodeTrainingSet(const TrainingSet& set, const std::filesystem::path& folder);
// Decodes and validates (sizes, finiteness); relative image paths are resolved against `folder`.
TrainingSet DecodeTrainingSet(std::span<const uint8_t> bytes, const std::filesystem::path& folder,
                              const std::string& name_for_errors);
// Fails naming `name` and the first offending sample and field.
void ValidateTrainingSet(const TrainingSet& set, const std::string& name);

}  // namespace gombf::detail
