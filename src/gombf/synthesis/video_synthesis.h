// Synthetic ground-truth videos: a held-out identity (its own seed) with smooth, realistic head motion and
// expressions over time, written in the 300VW layout (io/video_folder.h):
//
//   DIR/imgs/NNNNNN.jpg      frames, 1-based
//   DIR/annot/NNNNNN.pts     the exact 68 landmarks (iBUG .pts, contour re-selected per frame)
//   DIR/ground_truth.csv     per frame: yaw/pitch/roll (degrees), t (cm), camera, δ per ARKit name
//   DIR/identity.json        α, seeds, camera, fps, model fingerprint, expression names
//   DIR/preview.mp4          the frames with the landmarks drawn (mp4v)
//
// Motion model (seeded): yaw up to ±40°, pitch ±20°, roll ±10°, each a sum of three slow sinusoids
// (periods 3–12 s); translation drift ±3 cm; distance varies ±20% around a face span of 35% of the
// width. Expressions: blinks every 2–5 s (0.25 s), speech-like jawOpen/funnel/pucker bursts at 3–5
// syllables/s during talking segments (2–5 s, pauses 1–3 s), slow smiles, occasional brow raises.
#pragma once

#include <filesystem>
#include <vector>

#include "gombf/geometry/camera.h"
#include "gombf/model/face_model.h"
#include "gombf/synthesis/face_transfer.h"
#include "gombf/synthesis/image_synthesis.h"

namespace gombf {

struct VideoSynthesisOptions {
  SynthStyle style = SynthStyle::kPhong;  // phong or ibl
  int width = 640, height = 480;
  int frames = 250;
  double fps = 25;
  uint64_t seed = 1;              // motion, lighting, background
  uint64_t identity_seed = 1000;  // identity and skin
  std::filesystem::path out_dir;
  std::filesystem::path backgrounds;  // ibl: photo folder (else procedural)
  int threads = 0;
  int supersampling = 2;
  int jpeg_quality = 92;
  bool write_preview = true;
  void Validate() const;
};

struct VideoSynthesisReport {
  int frames = 0;
  double seconds = 0;
  double frames_per_second = 0;
};

// The per-frame face states of a video (identity filled in from identity_seed).
std::vector<FaceState> SampleVideoTrajectory(const FaceModel& model, const PinholeCamera& camera,
                                             const VideoSynthesisOptions& options);

VideoSynthesisReport SynthesizeVideo(const FaceModel& model, const VideoSynthesisOptions& options);
// What SynthesizeVideo writes into out_dir (imgs/, annot/, preview.mp4, ground_truth.csv, identity.json).
OutputFolderLayout SynthVideoOutputLayout();

}  // namespace gombf
