// Synthetic test videos for the tracker: the procedural face (testing/procedural_faces.h) moving
// along a smooth trajectory, with exact per-frame ground truth, optionally absent for some frames.
// Used by the tracking tests and the CLI tests; the tiny tracker trained on procedural faces in
// seconds goes with it.
#pragma once

#include <optional>

#include <opencv2/core.hpp>

#include <functional>
#include <vector>

#include "gombf/fitting/landmark_fit.h"
#include "gombf/geometry/camera.h"
#include "gombf/geometry/motion_vector.h"
#include "gombf/model/face_model.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/regression/tracker_file.h"
#include "gombf/tracking/tracker.h"

namespace gombf::testing {

struct ProceduralVideo {
  PinholeCamera camera;
  Eigen::VectorXd identity;
  std::vector<cv::Mat> frames_bgr;
  std::vector<bool> face_visible;
  std::vector<MotionVector> truth;  // meaningful where face_visible
  std::vector<Landmarks2D> truth_landmarks;
};

// `frames` frames of width × height; the face is absent on frames i with hidden(i) (0-based).
ProceduralVideo MakeProceduralVideo(const FaceModel& model, const LandmarkBasis& basis, int frames, int width,
                                    int height, uint64_t seed, const std::function<bool(int)>& hidden = {});

// A small GoMBF cascade trained on procedural faces (a few seconds on 2 cores).
TrainedTracker TrainTinyProceduralTracker(const FaceModel& model, int images = 60, int stages = 5, uint64_t seed = 11);

// An initializer that "detects" the face wherever the video shows one, by fitting the model to the
// ground-truth landmarks (what Haar + dlib would deliver on a real face); frame n is video frame n − 1.
// With `mirror_pixel_origin` set, a frame that is the video's frame flipped left-right (what a mirrored
// track, TrackerOptions::mirror_track, sees) gets the truth mirrored in that pixel convention.
NumberedFrameInitializer GroundTruthInitializer(const ProceduralVideo& video, const LandmarkFitter& fitter,
                                                std::optional<double> mirror_pixel_origin = std::nullopt);

}  // namespace gombf::testing
