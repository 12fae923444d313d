// dlib's 68-point shape predictor, loaded fast. Debian's file (99 MB) stores its 16 M floats in dlib's
// portable mantissa/exponent encoding, and dlib::deserialize spends about 0.7 s turning them back into
// floats, most of `gombf track`'s start-up. The first load decodes the file (with gombf's own reader of
// dlib's format, below), rebuilds the predictor from those arrays through dlib's public constructor and
// keeps the arrays in a gombf container in the cache folder only when the rebuilt predictor's dlib
// serialisation equals the file byte for byte: every later load reads raw arrays and builds exactly
// the predictor dlib would have decoded.
#pragma once

#include <dlib/image_processing/shape_predictor.h>

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace gombf::detail {

// A shape predictor as flat arrays: C cascades of T trees, each a complete binary tree of S splits and
// S + 1 leaves; F feature pixels per cascade, each an anchor landmark and an offset from it in the
// predictor's normalised face frame. The view is what the predictor is built from (the arrays of a
// parsed file, or the sections of a mapped cache file, without a copy).
struct ShapePredictorSizes {
  uint32_t parts = 0, cascades = 0, trees = 0, splits = 0, features = 0;
  bool operator==(const ShapePredictorSizes&) const = default;
};

struct ShapePredictorView {
  ShapePredictorSizes sizes;
  std::span<const float> initial_shape;      // 2 × parts: x0, y0, x1, y1, …
  std::span<const uint32_t> split_features;  // cascades × trees × splits × (idx1, idx2)
  std::span<const float> split_thresholds;   // cascades × trees × splits
  std::span<const float> leaf_values;        // cascades × trees × (splits + 1) × 2 parts
  std::span<const uint32_t> anchors;         // cascades × features
  std::span<const float> anchor_offsets;     // cascades × features × (x, y)
};

struct ShapePredictorArrays {
  ShapePredictorSizes sizes;
  std::vector<float> initial_shape;
  std::vector<uint32_t> split_features;
  std::vector<float> split_thresholds;
  std::vector<float> leaf_values;
  std::vector<uint32_t> anchors;
  std::vector<float> anchor_offsets;
  ShapePredictorView View() const {
    return {sizes, initial_shape, split_features, split_thresholds, leaf_values, anchors, anchor_offsets};
  }
};

// Reads a dlib-serialised dlib::shape_predictor (version 1, uniform tree depth and feature counts, as
// dlib's trainer writes them). Fails (gombf::Error) on anything else; the caller then uses dlib.
ShapePredictorArrays ParseDlibShapePredictor(std::span<const uint8_t> bytes);

// The predictor these arrays describe (dlib's public constructor; the feature pixels are chosen so that
// dlib's own encoding gives back exactly the stored anchors and offsets, or this fails).
// The sizes must match the arrays (checked).
dlib::shape_predictor BuildShapePredictor(const ShapePredictorView& predictor);

// The cache file for `predictor_file` in the gombf cache folder (empty when there is none).
std::filesystem::path ShapePredictorCacheFile(const std::filesystem::path& predictor_file);

// Loads `predictor_file`: from `cache_file` when it is a valid cache of this very file (its size and
// modification time, dlib's version, magic, format version, CRC-32), else by decoding the file and
// then writing the cache (atomically; only when the rebuilt predictor is byte-identical, see above).
// A damaged or stale cache is logged and replaced. Empty `cache_file`: no cache. Fails naming the file
// when it is not a dlib shape predictor.
dlib::shape_predictor LoadShapePredictor(const std::filesystem::path& predictor_file,
                                         const std::filesystem::path& cache_file);

}  // namespace gombf::detail
