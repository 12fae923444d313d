// What the tracker reports per frame and at the end of a run (pure data; writers in track_outputs.h).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

#include "gombf/core/cpu_time.h"  // ThreadCpuSeconds, used with the timings below
#include "gombf/core/landmarks.h"
#include "gombf/geometry/motion_vector.h"
#include "gombf/projection/face_projection.h"
#include "gombf/tracking/failure_detection.h"

namespace gombf {

enum class ResultOrigin { kNone, kTracked, kInitialized };
std::string_view ResultOriginName(ResultOrigin source);  // "none", "tracked", "initialised"

struct FrameResult {
  int64_t frame_number =
      0;  // the frame's own number (FrameNumber: file name, else 1-based order); = landmarks/NNNNNN.pts
  double timestamp_ms = 0;                    // the source's timestamp (video position, camera clock, or index / fps)
  bool success = false;                       // false: no usable face; motion and landmarks are then meaningless
  ResultOrigin source = ResultOrigin::kNone;  // how the values were obtained
  // Confidence of the candidate in [0, 1]; kept for failed frames when a candidate was evaluated
  // (so the CSV shows how close it came), 0 when there was none.
  double confidence = 0;
  bool confidence_known = false;
  ConfidenceParts parts;
  std::string failure_reason;                      // why success is false, empty otherwise
  MotionVector motion;                             // δ, θ (radians), t (cm, camera frame), D (px)
  Landmarks2D landmarks_px = Landmarks2D::Zero();  // projected model landmarks + D
  LandmarkSelection selection{};
};

// Wall time spent in one part of the loop, CPU time of the thread that ran it, and how many frames went
// through it. On a shared machine the wall time includes waiting for a core; the CPU time is the cost
// itself (for the regression it counts the calling thread only, so it is the full cost with --threads 1).
struct PartTiming {
  double seconds = 0;
  double cpu_seconds = 0;
  int64_t frames = 0;
  void Add(double wall, double cpu = 0) {
    seconds += wall;
    cpu_seconds += cpu;
    ++frames;
  }
  double cpu_ms_per_frame() const { return frames > 0 ? 1000.0 * cpu_seconds / frames : 0.0; }
  // Frames per second of this part alone (0 when unused).
  double fps() const { return seconds > 0 ? frames / seconds : 0.0; }
  double ms_per_frame() const { return frames > 0 ? 1000.0 * seconds / frames : 0.0; }
};

struct TrackingSummary {
  int64_t frames = 0;              // frames read
  int64_t tracked = 0;             // success = 1
  int64_t initialized_frames = 0;  // frames whose values came from the initializer
  int64_t reinitializations = 0;   // successful initializations after the first
  int64_t detection_attempts = 0;  // initializer calls (found or not)
  int64_t losses = 0;              // times the tracker went from tracking to lost
  int64_t false_starts = 0;        // losses soon after an initialization, before the mean face patch was
                                   // complete: appearance (and an identity from that start) discarded
  bool interrupted = false;
  double wall_seconds = 0;  // the whole loop
  // Parts of the loop. `regression` is the per-frame tracking (neighbours, L cascades, mean, contour,
  // confidence) on frames tracked from the previous frame; `init` is every initializer call.
  // `decode` runs on its own thread (overlapping the rest), so the parts do not add up to the wall time.
  PartTiming decode, regression, init, writing, overlay;
  // The periodic face checks (TrackerOptions::verify_every), a part of `regression`'s time.
  PartTiming verification;
  // The landmark detector's runs for the per-person calibration (TrackerOptions::calibration), a part of
  // `regression`'s time.
  PartTiming calibration;
  // The mirrored track (TrackerOptions::mirror_track): its whole frame (flip, tracking, initialisations),
  // on top of the parts above, and the frames whose reported landmarks are the two tracks' mean.
  PartTiming mirror;
  int64_t mirror_averaged = 0;
  // Wall time of the frames that needed no initializer call, end of one frame to end of the next
  // (waiting for the decoder included): the real speed of the steady loop.
  PartTiming steady;
  double steady_fps() const { return steady.fps(); }
  double share_tracked() const { return frames > 0 ? static_cast<double>(tracked) / frames : 0.0; }
};

nlohmann::json SummaryToJson(const TrackingSummary& summary);
// A few human-readable lines (printed at the end of `gombf track`).
std::string FormatSummary(const TrackingSummary& summary);

}  // namespace gombf
