// A small parametric stand-in for the face model and procedurally drawn face images with exact
// labels: lets the regression and tracking layers be trained, tested and benchmarked in seconds and
// without the shared ICT data. The model has the 68 iBUG landmarks laid out on a head-sized 3D
// surface (outer eye corners 8.9 cm apart, like ICT), two contour candidates per jaw landmark, two
// identity modes (face width, face height) and four expressions (jawOpen, mouthSmile, browRaise,
// eyeBlink). An image is noise plus a blurred drawing of its landmarks (face region, brows, eyes,
// nose, lips): enough appearance for shape-indexed pixels to see where the landmarks are.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <vector>

#include "gombf/core/landmarks.h"
#include "gombf/io/training_set.h"
#include "gombf/model/face_model.h"

namespace gombf::testing {

FaceModel ProceduralFaceModel();

// Grey image of the given size showing a face at `landmarks_px` over seeded noise.
cv::Mat DrawProceduralFace(const Landmarks2D& landmarks_px, int width, int height, uint64_t seed);

struct ProceduralSet {
  TrainingSet set;            // exact labels: landmarks_px = projection(α, δ, θ, t) + D
  std::vector<cv::Mat> grey;  // the images, one per sample
};

// `count` labelled samples of `model` (random α, δ, pose within ±20° yaw, ±10° pitch and roll, about
// 55 cm away, small D), drawn at width × height with the default camera for that size. Seeded per
// sample.
ProceduralSet MakeProceduralSet(const FaceModel& model, int count, uint64_t seed, int width = 192, int height = 192,
                                const std::string& source = "procedural");

// Writes the images as PNG into `folder` and the set as `folder/<name>.gds`; returns the .gds path.
std::filesystem::path WriteProceduralSet(ProceduralSet& set, const std::filesystem::path& folder,
                                         const std::string& name);

}  // namespace gombf::testing
