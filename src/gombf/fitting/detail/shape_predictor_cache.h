// dlib's 68-point shape predictor, loaded fast. Debian's file (99 MB) stores its 16 M floats in dlib's
// portable mantissa/exponent encoding, and dlib::deserialize spends about 0.7 s turning them back into
// floats, most of `gombf track`'s start-up. The first load decodes the file (with gombf's own reader of
// dlib's format, below), rebuilds the predictor from those arrays through dlib's public constructor and
// keeps the arrays in a gombf container in the cache folder only when the rebuilt predictor's dlib
// serialisation equals the file byte for byte. Every later load maps the cache file and predicts on its
// arrays in place (FlatShapePredictor), exactly as dlib's decoded predictor would.
#pragma once

#include <dlib/image_processing/shape_predictor.h>

#include <variant>

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "gombf/fitting/detail/flat_shape_predictor.h"

namespace gombf::detail {

// Reads a dlib-serialised dlib::shape_predictor (version 1, uniform tree depth and feature counts, as
// dlib's trainer writes them). Fails (gombf::Error) on anything else; the caller then uses dlib.
ShapePredictorArrays ParseDlibShapePredictor(std::span<const uint8_t> bytes);

// The predictor these arrays describe (dlib's public constructor; the feature pixels are chosen so that
// dlib's own encoding gives back exactly the stored anchors and offsets, or this fails).
// The sizes must match the arrays (checked).
dlib::shape_predictor BuildShapePredictor(const ShapePredictorView& predictor);

// The cache file for `predictor_file` in the gombf cache folder (empty when there is none).
std::filesystem::path ShapePredictorCacheFile(const std::filesystem::path& predictor_file);

// What the landmark detector predicts with: the predictor's arrays read in place (from the cache file,
// or parsed and verified on a first load), or dlib's own object when gombf's reader cannot take the file
// or the cache cannot be written.
using LoadedShapePredictor = std::variant<FlatShapePredictor, dlib::shape_predictor>;

// Loads `predictor_file`: from `cache_file` when it is a valid cache of this very file (its size and
// modification time, dlib's version, magic, format version, CRC-32), else by decoding the file and
// then writing the cache (atomically; only when the rebuilt predictor is byte-identical, see above).
// A damaged or stale cache is logged and replaced. Empty `cache_file`: no cache. Fails naming the file
// when it is not a dlib shape predictor.
LoadedShapePredictor LoadShapePredictor(const std::filesystem::path& predictor_file,
                                        const std::filesystem::path& cache_file);

// dlib's object for a loaded predictor (built from the arrays for a flat one): for serialising it.
dlib::shape_predictor ToDlibShapePredictor(const LoadedShapePredictor& predictor);

}  // namespace gombf::detail
