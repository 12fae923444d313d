// The whole `gombf track` loop: frames from a FrameSource (decoded on their own thread), the
// FaceTracker, the outputs (track_outputs.h), the frame sinks (frame_sink.h: the live streams), the overlay
// video and the live window.
//
// Interruptible: InterruptRequested() (core/progress.h, SIGINT) is checked after every frame; the
// frame in hand is finished and written, files are closed, the summary says "interrupted".
// A source that breaks mid-way (a truncated video, a camera that stops) ends the loop after the last
// good frame: everything up to it is written and closed, then the error is re-thrown.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gombf/io/frame_source.h"
#include "gombf/model/face_model.h"
#include "gombf/render/overlay.h"
#include "gombf/tracking/frame_sink.h"
#include "gombf/tracking/neutral_calibration.h"
#include "gombf/tracking/output_smoothing.h"
#include "gombf/tracking/track_outputs.h"
#include "gombf/tracking/tracker.h"

namespace gombf {

// Draws one frame's result: the tracked mesh as a wireframe, the 68 landmarks, and a status line.
class TrackOverlay {
 public:
  explicit TrackOverlay(const FaceModel& model);
  // `image` is the BGR frame, drawn on in place. `fps` < 0 leaves it out of the status line.
  void Draw(cv::Mat& image, const FrameResult& result, const Eigen::VectorXd& identity, const PinholeCamera& camera,
            double fps = -1) const;

 private:
  const FaceModel& model_;
  FaceWireframe wireframe_;
  mutable Eigen::Matrix3Xf vertices_in_cam_;  // only the wireframe's vertices are filled
};

struct TrackSessionOptions {
  TrackOutputOptions outputs;
  bool overlay_video = false;  // DIR/overlay.mp4
  bool show = false;           // a window with the overlay and the fps (needs a display)
  int64_t max_frames = -1;     // stop after this many frames; −1: all
  int prefetch_frames = 4;     // decoded ahead (1 for live cameras)
  std::string tracker_file;    // recorded in identity.json and summary.json
  std::string input_description;
  bool quiet = false;  // no progress lines
  // Live streams and other consumers (not owned): each gets every frame's result, the one the files get,
  // right after the files are written; their Summary() goes into summary.json "streams".
  std::vector<FrameSink*> sinks;
  // Post-processing of each frame's result before every output (CSV, .pts, meshes, overlay, sinks), in
  // this order; the tracker's own state never sees it. None by default (the paper).
  std::optional<OutputSmoothingOptions> smoothing;  // One Euro filter per channel (output_smoothing.h)
  int neutral_frames = 0;                           // > 0: record the rest face over the first N frames with a face
  std::optional<NeutralFace> neutral;               // a rest face read from a file (not with neutral_frames)
  std::filesystem::path neutral_save;               // write the recorded rest face here (needs neutral_frames)
  void Validate() const;
};

// Fails with a clear message when `show` is asked for and there is no display to show it on.
void CheckDisplayAvailable();

// Runs the loop to the end of the source (or max_frames, or an interrupt) and returns the summary
// (also written to summary.json).
TrackingSummary RunTrackSession(FrameSource& source, FaceTracker& tracker, const FaceModel& model,
                                const TrackSessionOptions& options);

}  // namespace gombf
