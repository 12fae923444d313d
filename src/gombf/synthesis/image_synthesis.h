// Synthetic training images with exact labels (the paper's SynData1–3), written as image files plus a
// .gds training set (io/training_set.h).
//
//   phong    (SynData1) procedural skin albedo, one of 72 Phong light settings, Gaussian-noise background.
//   ibl      (SynData2) SH lighting from an environment image (--env) or the lighting prior, photo
//            backgrounds (--backgrounds, random crops) or procedural ones.
//   transfer (SynData3) a labelled real photo's face moved to a new pose and expression (face_transfer.h).
//
// Structure (as in the paper): heads of 120 images = 30 pose/expression slots × 4 lights. Slots 0–9:
// neutral expression, sampled pose; 10–19: near-frontal pose (±5°), sampled expression; 20–29: both
// sampled. Poses and expressions come from a labelled set (--poses) when given, else from the prior in
// scene_prior.h. Every random choice is seeded per head / slot / image, so the output does not depend on
// the thread count, and the same seed gives the same bytes.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "gombf/core/output_paths.h"
#include "gombf/io/training_set.h"
#include "gombf/model/face_model.h"

namespace gombf {

enum class SynthStyle { kPhong, kIbl, kTransfer };
SynthStyle ParseSynthStyle(const std::string& name);  // "phong", "ibl", "transfer"
std::string_view SynthStyleName(SynthStyle style);

struct ImageSynthesisOptions {
  SynthStyle style = SynthStyle::kPhong;
  int count = 100;
  int size = 450;  // square images (phong, ibl); transfer keeps each source photo's size
  uint64_t seed = 1;
  std::filesystem::path out_dir;
  std::filesystem::path poses;         // optional labelled .gds: poses and expressions to sample from
  std::filesystem::path backgrounds;   // ibl: folder of photos
  std::filesystem::path environments;  // ibl: folder of equirectangular environment images
  std::filesystem::path source;        // transfer: labelled .gds whose samples have images
  int threads = 0;                     // 0: all cores
  int supersampling = 2;
  std::string image_extension = ".jpg";  // ".jpg" or ".png"
  int jpeg_quality = 95;
  bool show_progress = true;
  void Validate() const;
};

struct ImageSynthesisReport {
  int images = 0;
  double seconds = 0;
  double images_per_second = 0;
  std::filesystem::path training_set;   // out_dir/train.gds
  std::filesystem::path contact_sheet;  // out_dir/contact-sheet.png: 24 images with their landmarks
};

// Writes out_dir/images/NNNNNN.<ext>, out_dir/train.gds and out_dir/contact-sheet.png. Stops cleanly on Ctrl-C (the set
// then holds the images finished so far).
ImageSynthesisReport SynthesizeImages(const FaceModel& model, const ImageSynthesisOptions& options);
// What SynthesizeImages writes into out_dir (images/, train.gds, contact-sheet.png; after an interrupt
// the images so far go to train.interrupted.gds instead of train.gds).
OutputFolderLayout SynthImagesOutputLayout();

}  // namespace gombf
