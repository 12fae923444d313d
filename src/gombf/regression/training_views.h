// Views of training images: a sample may describe its image file mirrored left-right and/or resized
// (io/training_set.h: TrainingSample::mirrored, image_scale). Resized views present the real faces at
// the sizes a webcam gives (outer-eye distance 40–85 px in 640×480) as well as at the crops' own
// ~115 px, so the ferns learn the appearance of small, blurred faces too. The geometry of a resized
// view is exact: landmarks and principal point follow OpenCV's pixel-centre mapping
// x' = (x − o + ½)·k − ½ + o, the focal length and D scale by k; α, δ, θ and t are unchanged.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>

#include "gombf/io/training_set.h"

namespace gombf {

// The view of `file_image` (the decoded file) that `sample` describes: flipped when sample.mirrored,
// then resized to sample.width × sample.height (area averaging) when those differ from the file's size.
// Fails naming the image when the file's size cannot give the sample's.
cv::Mat SampleView(const cv::Mat& file_image, const TrainingSample& sample);

// `sample` resized by about `scale` (< 1 shrinks): the view's size is rounded to whole pixels and the
// labels follow the exact per-axis scale.
TrainingSample ScaledSample(const TrainingSample& sample, double scale);

struct ScaledViewOptions {
  // Extra views per sample; 0 replaces each sample by one view instead (the set keeps its size).
  int copies = 1;
  // Each view's outer-eye distance is drawn log-uniformly in this range (px); a view is never larger
  // than its sample (a sample already smaller than the drawn size keeps its own size).
  double min_eye_px = 40, max_eye_px = 100;
  uint64_t seed = 1;
  void Validate() const;
};

// The set with scaled views added (or substituted). Deterministic in the seed, whatever the thread count.
TrainingSet AddScaledViews(const TrainingSet& set, const ScaledViewOptions& options);

// Photometric variation of the training views. Webcam frames are noisier, softer, compressed and lit
// differently from the annotated photos, and every node test of a fern compares two pixels, so what it
// learnt on clean photos flips on a noisy frame. A share of the views is degraded, each with its own
// draw: contrast about the view's mean grey, then Gaussian blur, additive Gaussian noise, JPEG
// re-encoding. The geometry (labels) is unchanged.
struct PhotometricViewOptions {
  double share = 0;                  // of the views degraded (0: none, the paper's clean images)
  double max_contrast_change = 0.3;  // gain uniform in [1 − c, 1 + c] about the mean grey
  double max_blur_sigma = 1.0;       // σ uniform in [0, this] px (0: no blur)
  double max_noise_sigma = 6.0;      // σ uniform in [0, this] grey levels (0: no noise)
  int min_jpeg_quality = 40;         // quality uniform in [this, 95]; 100: no re-encoding
  uint64_t seed = 1;
  void Validate() const;  // fails naming the bad option
  bool active() const { return share > 0; }
};

// View `index` of a set, degraded when its draw falls in options.share (the same result for the same
// seed and index, whatever the thread count); the view itself otherwise.
cv::Mat PhotometricView(const cv::Mat& grey, const PhotometricViewOptions& options, uint64_t index);

}  // namespace gombf
