// What `gombf track --out DIR` writes, frame by frame:
//
//   tracking.csv        one row per frame read (see TrackingCsvWriter for the columns)
//   landmarks/NNNNNN.pts  the 68 landmarks of every tracked frame (300VW layout: the frame's own number,
//                        FrameNumber; frames without a face have no file)
//   meshes/NNNNNN.obj   with obj_every = N > 0: the full kept mesh of every N-th tracked frame
//   identity.json       α, camera, model fingerprint (written once the identity is known)
//   summary.json        the TrackingSummary (written at the end; "complete" says whether the whole input
//                        was tracked, "outputs" what each file holds)
//   overlay.mp4         with --overlay (written as overlay.partial.mp4, renamed when closed)
//
// The CSV is streamed, not written atomically: each row is formatted whole, written with one call and
// flushed, so the file is well-formed up to the last frame read even when the run is interrupted or
// killed. The .pts, .obj and .json files are written atomically.
#pragma once

#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "gombf/core/output_paths.h"
#include "gombf/geometry/camera.h"
#include "gombf/model/face_model.h"
#include "gombf/tracking/frame_result.h"

namespace gombf {

// tracking.csv columns, in order:
//   frame            the frame's own number (= the .pts file number)
//   timestamp_ms     the source's timestamp
//   success          1 tracked, 0 no usable face
//   confidence       [0, 1]; for failed frames the rejected candidate's confidence, empty if none
//   source           tracked | initialized | none
//   yaw, pitch, roll degrees (geometry/rotation.h convention)
//   tx, ty, tz       model origin in the camera frame, cm (model units)
//   <expression names>  δ, one column per model expression, ARKit names in model order
//   x_0..x_67, y_0..y_67  landmarks, pixels (0-based iBUG order)
// Failed frames: success = 0 and every field after `source` empty.
class TrackingCsvWriter {
 public:
  TrackingCsvWriter(const std::filesystem::path& path, const std::vector<std::string>& expression_names);
  ~TrackingCsvWriter();
  TrackingCsvWriter(const TrackingCsvWriter&) = delete;
  TrackingCsvWriter& operator=(const TrackingCsvWriter&) = delete;

  void Write(const FrameResult& frame);
  void Close();
  static std::vector<std::string> Header(const std::vector<std::string>& expression_names);

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  size_t num_expressions_ = 0;
  std::string line_;  // reused row buffer
};

enum class MeshFrame { kCamera, kModel };
std::string_view MeshFrameName(MeshFrame frame);
MeshFrame ParseMeshFrame(std::string_view name);  // "camera" or "model"; fails otherwise

struct TrackOutputOptions {
  std::filesystem::path dir;
  bool write_pts = true;
  int obj_every = 0;  // 0: no meshes
  MeshFrame obj_frame = MeshFrame::kCamera;
  // The model's fingerprint for identity.json, as its file stores it; unset: computed from the model
  // (an FNV-1a pass over its 42 MB, about 50 ms inside the tracking loop).
  std::optional<uint64_t> model_fingerprint;
  void Validate() const;
};

// Everything a track run writes into its folder (what `gombf track --overwrite` clears first).
OutputFolderLayout TrackOutputLayout();
// overlay.mp4 is written as this name and renamed when the video is complete (also after an
// interrupt): a killed run never leaves an unplayable overlay.mp4.
inline constexpr char kOverlayVideoName[] = "overlay.mp4";
inline constexpr char kOverlayVideoTemporaryName[] = "overlay.partial.mp4";

// The per-run writer: CSV, .pts, .obj, identity.json and summary.json in one folder.
class TrackOutputs {
 public:
  TrackOutputs(TrackOutputOptions options, const FaceModel& model);

  const TrackOutputOptions& options() const { return options_; }
  // identity.json: α, camera, the model's fingerprint and expression names, where α came from.
  void WriteIdentity(const Eigen::VectorXd& identity, const PinholeCamera& camera, const std::string& tracker_file,
                     const std::vector<int64_t>& identity_frames);
  // One frame: a CSV row always; .pts (and .obj every obj_every tracked frames) when tracked.
  void WriteFrame(const FrameResult& frame, const Eigen::VectorXd& identity);
  void WriteSummary(const TrackingSummary& summary, const nlohmann::json& extra = {});
  void Close() { csv_.Close(); }

  static std::filesystem::path PtsPath(const std::filesystem::path& dir, int64_t frame_number);
  static std::filesystem::path ObjPath(const std::filesystem::path& dir, int64_t frame_number);

 private:
  TrackOutputOptions options_;
  const FaceModel& model_;
  TrackingCsvWriter csv_;
  int64_t tracked_frames_ = 0;
};

// The full kept mesh as Wavefront OBJ (vertices in cm, triangles 1-based, counter-clockwise outside).
// MeshFrame::kCamera: posed, R·v + t in the camera frame (OpenCV axes: x right, y down, z forward), so
// it projects onto the image with the run's camera; kModel: the model frame (x left of the subject, y
// up, z toward the viewer) with α and δ applied and no pose.
void WriteMeshObj(const std::filesystem::path& path, const FaceModel& model, const Eigen::VectorXd& identity,
                  const MotionVector& motion, MeshFrame frame);

}  // namespace gombf
