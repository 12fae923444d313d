// The end-to-end demo (`gombf demo`): on a fresh machine with only the face model it
//   1. renders the model in a few expressions and poses (gallery/, contact sheet),
//   2. synthesises a labelled training set (SynData1 phong + SynData2 ibl, `gombf synth images`),
//   3. trains a small GoMBF-Cascade (`gombf train`), with a convergence plot,
//   4. synthesises a held-out ground-truth video of another identity (`gombf synth video`),
//   5. tracks it (`gombf track`: overlay.mp4, tracking.csv, landmarks/),
//   6. scores it against the ground truth (`gombf track-eval`): landmark error per frame, rotation
//      error in degrees, expression error; plots and report.md.
// With `faces` (a 300-W style folder of annotated faces) steps 2–6 use real data instead: the faces are
// labelled (`gombf label`), a few are held out as pseudo-videos (`gombf synth warp-video`) that are
// tracked and scored, and the real clips in `videos` are tracked (no ground truth: tracked share,
// confidence and speed).
//
// Every step's outputs are written atomically and stamped (pipeline_steps.h StepCache): a re-run
// skips finished steps, an interrupted step runs again, `fresh` redoes everything.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "gombf/core/output_paths.h"
#include "gombf/regression/cascade.h"

namespace gombf {

struct DemoOptions {
  std::filesystem::path model;  // .gfm
  std::filesystem::path out = "out/demo";
  bool fresh = false;
  // `out` may be empty, an earlier demo (continued) or, with overwrite, anything: gombf's entries
  // (DemoOutputLayout) are deleted first and every step runs again.
  bool overwrite = false;
  std::filesystem::path faces;                // optional: a 300-W style folder (real training data)
  std::vector<std::filesystem::path> videos;  // optional: real clips to track (with `faces`)
  int threads = 0;

  // Sizes (the defaults take about 4–8 minutes on 2 busy cores).
  int gallery_size = 450;
  bool full_gallery = true;  // 9 shots; false: 3
  int phong_images = 400;    // SynData1
  int ibl_images = 200;      // SynData2
  int image_size = 300;
  int supersampling = 2;
  int max_real_images = 0;  // with `faces`: label at most N (0: all)
  int held_out_faces = 3;   // with `faces`: pseudo-videos of faces kept out of training
  // The GoMBF-Cascade trained (T = 8, K = 60 per modality, F = 5, M = 400, 20 + 6 + 6 starts per image;
  // the rest CascadeOptions' defaults). Its seed and threads are not used: the demo's own below are.
  CascadeOptions cascade = DemoCascade();
  int video_frames = 250;
  int video_width = 640, video_height = 480;
  int tracker_starts = 20;  // L
  uint64_t seed = 1;
  uint64_t test_identity_seed = 4242;  // the held-out person (training identities use other seeds)

  // The cascade's default sizes above.
  static CascadeOptions DemoCascade();
  // A preset that runs in seconds (for tests): tiny images, 2 stages, a few frames.
  static DemoOptions Tiny();
  void Validate() const;
};

struct DemoResult {
  std::filesystem::path report;                // OUT/report.md
  std::filesystem::path tracking_csv;          // OUT/tracking.csv
  std::filesystem::path overlay;               // OUT/overlay.mp4
  std::vector<std::filesystem::path> written;  // every main output
  // The held-out video's errors (tracked frames; NaN when none).
  double landmark_error_mean = 0, rotation_error_mean_deg = 0, expression_error_mean = 0;
  int frames = 0, tracked = 0;
};

DemoResult RunDemo(const DemoOptions& options);
// What the demo writes into its folder (what overwrite deletes).
OutputFolderLayout DemoOutputLayout();

}  // namespace gombf
