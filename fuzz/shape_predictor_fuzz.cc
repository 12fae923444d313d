// libFuzzer target for gombf's reader of dlib-serialised shape predictors (the start-up cache of
// fitting/detail/shape_predictor_cache.h): any input must either parse or fail with gombf::Error —
// never crash, hang or read out of bounds; what parses must rebuild a dlib predictor (or fail
// cleanly) whose dlib serialisation parses back to the same arrays, and the in-place predictor
// (flat_shape_predictor.h) must accept the arrays whenever that rebuild does.
#include <dlib/serialize.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <span>

#include "gombf/core/error.h"
#include "gombf/fitting/detail/shape_predictor_cache.h"

namespace {

bool SameArrays(const gombf::detail::ShapePredictorArrays& a, const gombf::detail::ShapePredictorArrays& b) {
  // Bit for bit, except that −0 and +0 are one value: dlib's float encoding has no negative zero, so a
  // negative value that underflows to −0 when decoded (as dlib decodes it too) is written back as +0.
  auto same_floats = [](const std::vector<float>& x, const std::vector<float>& y) {
    if (x.size() != y.size()) return false;
    for (size_t i = 0; i < x.size(); ++i)
      if (std::memcmp(&x[i], &y[i], sizeof(float)) != 0 && !(x[i] == 0 && y[i] == 0)) return false;
    return true;
  };
  return a.sizes == b.sizes && same_floats(a.initial_shape, b.initial_shape) && a.split_features == b.split_features &&
         a.anchors == b.anchors && same_floats(a.split_thresholds, b.split_thresholds) &&
         same_floats(a.leaf_values, b.leaf_values) && same_floats(a.anchor_offsets, b.anchor_offsets);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gombf::detail;
  ShapePredictorArrays arrays;
  try {
    arrays = ParseDlibShapePredictor(std::span<const uint8_t>(data, size));
  } catch (const gombf::Error&) {
    return 0;
  }
  bool flat_accepted = true;
  try {
    const FlatShapePredictor flat(arrays);
  } catch (const gombf::Error&) {
    flat_accepted = false;
  }
  dlib::shape_predictor rebuilt;
  try {
    rebuilt = BuildShapePredictor(arrays.View());
  } catch (const gombf::Error&) {
    return 0;  // e.g. an anchor no feature pixel encodes to: the loader then falls back to dlib
  }
  if (!flat_accepted) std::abort();  // the rebuild checks the same view first
  std::ostringstream out;
  dlib::serialize(rebuilt, out);
  const std::string bytes = out.str();
  const ShapePredictorArrays again =
      ParseDlibShapePredictor({reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()});
  if (!SameArrays(arrays, again)) std::abort();
  return 0;
}
