// Pseudo-videos with exact ground truth from annotated stills: the face of an image (+ iBUG .pts) is
// moved along a smooth random path — translation, in-plane rotation, scale and brightness — and every
// frame's landmarks are the original ones under the very same similarity transform, so the
// annotation is exact by construction. Output: a 300VW video folder (imgs/NNNNNN.jpg,
// annot/NNNNNN.pts, frames from 000001) plus trajectory.csv with each frame's transform.
//
// Coordinates: the transform acts on 0-based pixel centres (OpenCV's convention); .pts values are
// shifted by `pts_origin` (1 for iBUG's Matlab convention) before and after, so landmarks and pixels
// move together exactly whatever the file's origin is.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "gombf/core/landmarks.h"

namespace gombf {

enum class WarpBorder { kReflect, kReplicate };
WarpBorder ParseWarpBorder(const std::string& name);  // "reflect" | "replicate"

struct WarpVideoOptions {
  int frames = 60;
  int width = 640, height = 480;
  // Height of the landmark box over the frame height at scale 1 (300VW faces cover roughly this).
  double face_share = 0.4;
  double max_translation = 0.15;      // face-centre offset, as a share of the frame width / height
  double max_rotation_deg = 20.0;     // in-plane
  double max_scale_change = 0.15;     // scale within [1/(1+s), 1+s] of the base scale
  double max_brightness_change = 0.15;  // gain within [1-b, 1+b]
  // Shortest period of the path's sinusoids, in frames: larger is slower motion.
  double min_period_frames = 40.0;
  double pts_origin = 1.0;            // pixel-centre coordinate of the top-left pixel in the .pts files
  WarpBorder border = WarpBorder::kReflect;  // fills the frame beyond the photo: never black wedges
  bool png = false;                   // imgs/ as PNG (lossless) instead of JPEG
  int jpeg_quality = 95;
  uint64_t seed = 1;
  void Validate() const;
};

struct WarpFrameParameters {
  int64_t number = 0;                      // 300VW frame number, from 1
  Eigen::Vector2d translation_px = Eigen::Vector2d::Zero();  // face-centre offset from the frame centre
  double rotation_rad = 0;
  double scale = 1;                        // relative to the base scale
  double brightness_gain = 1;
  Eigen::Matrix<double, 2, 3> frame_from_source;  // 0-based pixel centres, source photo → frame
};

// The smooth path for a source of that size and landmarks (deterministic in options.seed).
std::vector<WarpFrameParameters> MakeWarpTrajectory(const Landmarks2D& source_landmarks_pts,
                                                    const WarpVideoOptions& options);
// One frame's image and landmarks (in the .pts convention of the source).
cv::Mat WarpFrameImage(const cv::Mat& source_bgr, const WarpFrameParameters& frame, const WarpVideoOptions& options);
Landmarks2D WarpLandmarks(const Landmarks2D& source_landmarks_pts, const WarpFrameParameters& frame,
                          const WarpVideoOptions& options);

// Writes one pseudo-video into `out` (a video folder). Returns the trajectory.
std::vector<WarpFrameParameters> WriteWarpVideo(const std::filesystem::path& image, const std::filesystem::path& pts,
                                                const std::filesystem::path& out, const WarpVideoOptions& options);

struct WarpFolderResult {
  std::vector<std::filesystem::path> videos;  // the video folders written (fewer when interrupted)
  std::vector<std::filesystem::path> skipped_images;  // images without .pts
};
// One pseudo-video per face of a 300-W style folder (io/face_folder.h): `count` faces spread evenly
// over the sorted listing (0: all). Each video's seed derives from options.seed and the face's index
// in the listing, so a face's video does not depend on `count` or the thread count. Video folders
// are named after the image's path inside `faces` ('/' → '_', extension dropped).
WarpFolderResult WriteWarpVideos(const std::filesystem::path& faces, const std::filesystem::path& out_root, int count,
                                 const WarpVideoOptions& options);

}  // namespace gombf
