#include "gombf/fitting/detail/flat_shape_predictor.h"

#include <cstring>

#include "gombf/core/error.h"

namespace gombf::detail {

void CheckShapePredictorView(const ShapePredictorView& view) {
  const ShapePredictorSizes& n = view.sizes;
  GOMBF_CHECK(n.parts >= 1 && n.cascades >= 1 && n.trees >= 1 && n.splits >= 1 && n.features >= 1 &&
                  ((n.splits + 1) & n.splits) == 0,
              "shape predictor: {} parts, {} cascades, {} trees, {} splits (a complete tree has 2^d - 1), {} features",
              n.parts, n.cascades, n.trees, n.splits, n.features);
  const size_t trees = size_t{n.cascades} * n.trees;
  const size_t shape_size = 2 * size_t{n.parts};
  GOMBF_CHECK(view.initial_shape.size() == shape_size && view.split_features.size() == trees * n.splits * 2 &&
                  view.split_thresholds.size() == trees * n.splits &&
                  view.leaf_values.size() == trees * (n.splits + 1) * shape_size &&
                  view.anchors.size() == size_t{n.cascades} * n.features &&
                  view.anchor_offsets.size() == 2 * view.anchors.size(),
              "shape predictor: array sizes do not match {} cascades × {} trees × {} splits, {} features, {} parts",
              n.cascades, n.trees, n.splits, n.features, n.parts);
  for (const uint32_t* feature = view.split_features.data();
       feature != view.split_features.data() + view.split_features.size(); ++feature)
    GOMBF_CHECK(LoadUnaligned(feature) < n.features, "shape predictor: a split reads feature pixel {} of {}",
                LoadUnaligned(feature), n.features);
  for (const uint32_t* anchor = view.anchors.data(); anchor != view.anchors.data() + view.anchors.size(); ++anchor)
    GOMBF_CHECK(LoadUnaligned(anchor) < n.parts, "shape predictor: anchor landmark {} of {}", LoadUnaligned(anchor),
                n.parts);
}

FlatShapePredictor::FlatShapePredictor(std::shared_ptr<const void> storage, const ShapePredictorView& view)
    : storage_(std::move(storage)), view_(view) {
  CheckShapePredictorView(view);
  const ShapePredictorSizes& n = view.sizes;
  const size_t shape_size = 2 * size_t{n.parts};
  initial_shape_.set_size(static_cast<long>(shape_size));
  std::memcpy(&initial_shape_(0), view.initial_shape.data(), shape_size * sizeof(float));
  anchors_.resize(n.cascades);
  anchor_offsets_.resize(n.cascades);
  for (uint32_t c = 0; c < n.cascades; ++c) {
    anchors_[c].resize(n.features);
    anchor_offsets_[c].resize(n.features);
    for (uint32_t f = 0; f < n.features; ++f) {
      const size_t i = size_t{c} * n.features + f;
      anchors_[c][f] = LoadUnaligned(view.anchors.data() + i);
      const float* offset = view.anchor_offsets.data() + 2 * i;
      anchor_offsets_[c][f] = dlib::vector<float, 2>(LoadUnaligned(offset), LoadUnaligned(offset + 1));
    }
  }
}

FlatShapePredictor::FlatShapePredictor(ShapePredictorArrays arrays)
    : FlatShapePredictor(std::make_shared<const ShapePredictorArrays>(std::move(arrays))) {}

FlatShapePredictor::FlatShapePredictor(const std::shared_ptr<const ShapePredictorArrays>& arrays)
    : FlatShapePredictor(arrays, arrays->View()) {}

void FlatShapePredictor::AddLeaves(uint32_t cascade, const std::vector<float>& feature_pixels,
                                   float* current_shape) const {
  const ShapePredictorSizes& n = view_.sizes;
  const size_t shape_size = 2 * size_t{n.parts};
  const size_t first_tree = size_t{cascade} * n.trees;
  for (size_t tree = first_tree; tree < first_tree + n.trees; ++tree) {
    const uint32_t* features = view_.split_features.data() + tree * n.splits * 2;
    const float* thresholds = view_.split_thresholds.data() + tree * n.splits;
    // dlib's regression_tree::operator(): left child 2i + 1 when the difference exceeds the threshold.
    uint32_t node = 0;
    while (node < n.splits) {
      const float difference =
          feature_pixels[LoadUnaligned(features + 2 * node)] - feature_pixels[LoadUnaligned(features + 2 * node + 1)];
      node = difference > LoadUnaligned(thresholds + node) ? 2 * node + 1 : 2 * node + 2;
    }
    const float* leaf = view_.leaf_values.data() + (tree * (n.splits + 1) + (node - n.splits)) * shape_size;
    for (size_t k = 0; k < shape_size; ++k) current_shape[k] += LoadUnaligned(leaf + k);
  }
}

template <typename Image>
dlib::full_object_detection FlatShapePredictor::Predict(const Image& image, const dlib::rectangle& box) const {
  dlib::matrix<float, 0, 1> current_shape = initial_shape_;
  std::vector<float> feature_pixels;
  for (uint32_t c = 0; c < view_.sizes.cascades; ++c) {
    dlib::impl::extract_feature_pixel_values(image, box, current_shape, initial_shape_, anchors_[c], anchor_offsets_[c],
                                             feature_pixels);
    AddLeaves(c, feature_pixels, &current_shape(0));
  }
  const dlib::point_transform_affine to_image = dlib::impl::unnormalizing_tform(box);
  std::vector<dlib::point> parts(view_.sizes.parts);
  for (size_t i = 0; i < parts.size(); ++i)
    parts[i] = to_image(dlib::impl::location(current_shape, static_cast<unsigned long>(i)));
  return dlib::full_object_detection(box, parts);
}

dlib::full_object_detection FlatShapePredictor::operator()(const dlib::cv_image<dlib::bgr_pixel>& image,
                                                           const dlib::rectangle& box) const {
  return Predict(image, box);
}

dlib::full_object_detection FlatShapePredictor::operator()(const dlib::cv_image<unsigned char>& image,
                                                           const dlib::rectangle& box) const {
  return Predict(image, box);
}

}  // namespace gombf::detail
