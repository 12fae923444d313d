// dlib's shape predictor evaluated in place on its flat arrays (the sections of a mapped cache file).
// dlib's own object holds its 65 MB of leaves in 120,000 separately allocated matrices; building it
// costs every page of them a fault, about 0.2-0.4 s of start-up on a machine with slow page faults,
// against a few milliseconds to map the cache file. The pixel sampling is dlib's own
// (impl::extract_feature_pixel_values), the tree walk and the leaf sums follow dlib's
// shape_predictor::operator() step for step, so the landmarks are dlib's bit for bit (tested).
#pragma once

#include <dlib/image_processing/full_object_detection.h>
#include <dlib/image_processing/shape_predictor.h>
#include <dlib/opencv/cv_image.h>

#include <cstdint>
#include <cstring>
#include <memory>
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

// A view's arrays may start at any byte of a mapped cache file (found by UBSan: misaligned uint32_t
// loads), so their scalars are read with memcpy.
template <typename T>
T LoadUnaligned(const T* address) {
  T value;
  std::memcpy(&value, address, sizeof(T));
  return value;
}

// Fails (gombf::Error) unless the arrays have the sizes `view.sizes` gives, the trees are complete and
// every split reads one of the cascade's feature pixels and every anchor is a landmark.
void CheckShapePredictorView(const ShapePredictorView& view);

class FlatShapePredictor {
 public:
  // Predicts with `view`'s arrays, which `storage` owns (a mapped file or a ShapePredictorArrays) and
  // keeps alive. Checks the sizes and every index (a split's feature pixels, an anchor's landmark).
  FlatShapePredictor(std::shared_ptr<const void> storage, const ShapePredictorView& view);
  // Predicts with arrays it owns (a parsed file's).
  explicit FlatShapePredictor(ShapePredictorArrays arrays);

  uint32_t num_parts() const { return view_.sizes.parts; }
  const ShapePredictorView& view() const { return view_; }

  // dlib's shape_predictor::operator()(image, box), with the same result.
  dlib::full_object_detection operator()(const dlib::cv_image<dlib::bgr_pixel>& image,
                                         const dlib::rectangle& box) const;
  dlib::full_object_detection operator()(const dlib::cv_image<unsigned char>& image, const dlib::rectangle& box) const;

 private:
  explicit FlatShapePredictor(const std::shared_ptr<const ShapePredictorArrays>& arrays);
  template <typename Image>
  dlib::full_object_detection Predict(const Image& image, const dlib::rectangle& box) const;
  // current_shape += the leaf each tree of `cascade` reaches on these feature pixels, tree by tree.
  void AddLeaves(uint32_t cascade, const std::vector<float>& feature_pixels, float* current_shape) const;

  std::shared_ptr<const void> storage_;
  ShapePredictorView view_;
  dlib::matrix<float, 0, 1> initial_shape_;
  // Per cascade, the feature pixels in dlib's encoding (what extract_feature_pixel_values takes).
  std::vector<std::vector<unsigned long>> anchors_;
  std::vector<std::vector<dlib::vector<float, 2>>> anchor_offsets_;
};

}  // namespace gombf::detail
