// Pseudo-videos with exact ground truth from annotated stills: the face of an image (+ iBUG .pts) is
// moved along a smooth random path — translation, in-plane rotation, scale and brightness — and every
// frame's landmarks are the original ones under the very same similarity transform, so the
// annotation is exact by construction. Output: a 300VW video folder (imgs/NNNNNN.jpg,
// annot/NNNNNN.pts, frames from 000001) plus trajectory.csv with each frame's transform and landmark
// motion, and source.txt with every option and the seed.
//
// Webcam scale by default (the sizes the project brief gives for 640×480 webcams): the outer-eye distance (points
// 37–46) at scale 1 is drawn per video in [55, 85] px of a 640×480 frame, and the path's time axis is rescaled so that
// the mean per-frame landmark motion is exactly `mean_motion` outer-eye distances (gentle 0.02 ≈ 300VW; fast 0.09). The
// frame beyond the photo is the same photo turned upside down, enlarged to cover the frame and strongly blurred, under
// a feathered edge: no second (mirrored) face a detector could find.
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
#include "gombf/core/output_paths.h"

namespace gombf {

// What fills the frame beyond the photo (never black wedges):
//   kFlippedBlur  the photo rotated 180°, enlarged to cover the frame, strongly blurred; the warped photo
//                 is composited over it with a feathered mask at its edges (no face copy in the frame)
//   kReflect      BORDER_REFLECT_101: mirrors the photo, and with it the face, into the frame
//   kReplicate    BORDER_REPLICATE: smears the edge pixels
enum class WarpBorder { kFlippedBlur, kReflect, kReplicate };
WarpBorder ParseWarpBorder(const std::string& name);  // "flipped-blur" | "reflect" | "replicate"
std::string WarpBorderName(WarpBorder border);

// Mean per-frame landmark motion, in outer-eye distances, of the --motion presets.
inline constexpr double kGentleMeanMotion = 0.02;  // webcam / 300VW: mostly 0.01–0.03 per frame
inline constexpr double kFastMeanMotion = 0.09;    // head turns: mean 0.08–0.1, peaks near 0.2
double MotionPreset(const std::string& name);      // "gentle" | "fast"

struct WarpVideoOptions {
  int frames = 60;
  int width = 640, height = 480;
  // Face size at scale 1: the outer-eye distance (points 37 and 46) is drawn per video uniformly in
  // [min, max] px. Both 0: the landmark box height is `face_share` × the frame height instead.
  double min_eye_distance_px = 55.0, max_eye_distance_px = 85.0;
  // Height of the landmark box over the frame height at scale 1 (used when the eye distances are 0).
  double face_share = 0.4;
  double max_translation = 0.15;        // face-centre offset, as a share of the frame width / height
  double max_rotation_deg = 18.0;       // in-plane
  double max_scale_change = 0.15;       // scale within [1/(1+s), 1+s] of the base scale
  double max_brightness_change = 0.15;  // gain within [1-b, 1+b]
  // Shortest period of the path's sinusoids, in frames, at the nominal rate.
  double min_period_frames = 40.0;
  // Target mean per-frame landmark motion (mean over frames 2..N of the mean over the 68 points of
  // |p(t) − p(t−1)| / outer-eye distance at t): the path's time axis is rescaled so that the video's
  // mean is exactly this. 0: the path at its nominal rate (min_period_frames decides the speed).
  double mean_motion = kGentleMeanMotion;
  double noise_sigma = 3.0;  // additive Gaussian noise, grey levels (0: none)
  // With the flipped-blur background: the photo shows only an ellipse around the face, this many times the
  // landmark box (centred 0.15 of its height above it, for the forehead), feathered; other people of a
  // group photo's crop stay out of the frame, so the annotated face is the only one (0: the whole crop).
  double photo_extent = 1.8;
  double pts_origin = 1.0;  // pixel-centre coordinate of the top-left pixel in the .pts files
  WarpBorder border = WarpBorder::kFlippedBlur;
  bool png = false;  // imgs/ as PNG (lossless) instead of JPEG
  int jpeg_quality = 80;
  // WriteWarpVideos: only faces in the fixed hold-out (IsHeldOutImage, io/training_set.h), which
  // `gombf train --exclude-holdout` / `--validation-holdout` keep out of training.
  bool holdout_only = false;
  uint64_t seed = 1;
  void Validate() const;
  // The defaults before webcam scale (face share 0.4, the nominal-rate path, ±20°, no noise, JPEG 95,
  // reflected borders): the demo's and experiments' cached pseudo-videos and documented figures.
  static WarpVideoOptions CropScale();
  bool uses_eye_distance() const { return max_eye_distance_px > 0; }
  // Every option as "name: value" lines (source.txt).
  std::string Describe() const;
};

struct WarpFrameParameters {
  int64_t number = 0;                                        // 300VW frame number, from 1
  Eigen::Vector2d translation_px = Eigen::Vector2d::Zero();  // face-centre offset from the frame centre
  double rotation_rad = 0;
  double scale = 1;  // relative to the base scale
  double brightness_gain = 1;
  Eigen::Matrix<double, 2, 3> frame_from_source;  // 0-based pixel centres, source photo → frame
  double path_time = 0;                           // where on the (time-scaled) path this frame is, nominal frames
  double eye_distance_px = 0;                     // outer-eye distance of this frame's landmarks
  // Mean over the 68 landmarks of |p(t) − p(t−1)| / eye_distance_px (0 for the first frame).
  double motion = 0;
};

// The smooth path for a source of that size and landmarks (deterministic in options.seed).
std::vector<WarpFrameParameters> MakeWarpTrajectory(const Landmarks2D& source_landmarks_pts,
                                                    const WarpVideoOptions& options);
// Mean and largest per-frame landmark motion (frames 2..N), in outer-eye distances.
struct WarpMotionStatistics {
  double mean = 0, max = 0;
};
WarpMotionStatistics MeasureWarpMotion(const std::vector<WarpFrameParameters>& frames);

// The static background of a video and the photo's feathered edge mask (kFlippedBlur; empty for the
// other border modes).
struct WarpBackground {
  cv::Mat image;         // frame size, the source's type
  cv::Mat feather_mask;  // source size, CV_32F in [0, 1]
};
// `source_landmarks_pts` (may be null): the face, for options.photo_extent.
WarpBackground MakeWarpBackground(const cv::Mat& source_bgr, const WarpVideoOptions& options,
                                  const Landmarks2D* source_landmarks_pts = nullptr);
// One frame's image and landmarks (in the .pts convention of the source). `background`: the video's
// MakeWarpBackground (computed here when null and needed). Noise is seeded by options.seed and the frame.
cv::Mat WarpFrameImage(const cv::Mat& source_bgr, const WarpFrameParameters& frame, const WarpVideoOptions& options,
                       const WarpBackground* background = nullptr);
Landmarks2D WarpLandmarks(const Landmarks2D& source_landmarks_pts, const WarpFrameParameters& frame,
                          const WarpVideoOptions& options);

// Writes one pseudo-video into `out` (a video folder). Returns the trajectory.
std::vector<WarpFrameParameters> WriteWarpVideo(const std::filesystem::path& image, const std::filesystem::path& pts,
                                                const std::filesystem::path& out, const WarpVideoOptions& options);

struct WarpFolderResult {
  std::vector<std::filesystem::path> videos;          // the video folders written (fewer when interrupted)
  std::vector<std::filesystem::path> skipped_images;  // images without .pts
};
// One pseudo-video per face of a 300-W style folder (io/face_folder.h): `count` faces spread evenly
// over the sorted listing (0: all). Each video's seed derives from options.seed and the face's index
// in the listing, so a face's video does not depend on `count` or the thread count. Video folders
// are named after the image's path inside `faces` ('/' → '_', extension dropped).
// What WriteWarpVideo writes into its video folder (imgs/, annot/, trajectory.csv, source.txt).
OutputFolderLayout WarpVideoOutputLayout();
// What WriteWarpVideos writes into its root: the video folders (recognised by their source.txt and
// trajectory.csv, as their names come from the faces).
OutputFolderLayout WarpVideosOutputLayout();

WarpFolderResult WriteWarpVideos(const std::filesystem::path& faces, const std::filesystem::path& out_root, int count,
                                 const WarpVideoOptions& options);

}  // namespace gombf
