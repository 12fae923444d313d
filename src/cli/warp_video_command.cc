// `gombf synth warp-video`: 300VW-layout pseudo-videos with exact landmarks from annotated stills.
#include <fmt/format.h>

#include "cli/command_registry.h"
#include "cli/option_ranges.h"
#include "cli/list_options.h"
#include "cli/output_options.h"
#include "gombf/core/error.h"
#include "gombf/synthesis/warp_video.h"

namespace gombf::cli {

namespace {

const CommandRegistration registration(45, [](CLI::App& app) {
  CLI::App* group = GroupCommand(app, "synth", "Synthetic training and test data");
  auto image = std::make_shared<std::string>();
  auto pts = std::make_shared<std::string>();
  auto faces = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto count = std::make_shared<int>(0);
  auto overwrite = std::make_shared<bool>(false);
  auto border = std::make_shared<std::string>("flipped-blur");
  auto eye_distance = std::make_shared<std::string>("55,85");
  auto motion = std::make_shared<std::string>("gentle");
  auto options = std::make_shared<WarpVideoOptions>();
  CLI::App* warp = group->add_subcommand(
      "warp-video",
      "Pseudo-video from an annotated still (or every face of a folder): the face moves along a smooth random path, "
      "the landmarks move exactly with it; writes imgs/NNNNNN.jpg + annot/NNNNNN.pts");
  auto* image_option = warp->add_option("--image", *image, "Annotated still (its .pts beside it unless --pts)");
  warp->add_option("--pts", *pts, "iBUG .pts of --image (default: same name, .pts)")->needs(image_option);
  auto* faces_option =
      warp->add_option("--faces", *faces, "300-W style folder (image + .pts pairs, nested): one video per face");
  faces_option->excludes(image_option);
  warp->add_option("--count", *count, "With --faces: this many faces, spread over the sorted listing (0: all)")
      ->needs(faces_option)
      ->check(IntegerIn(0, 100000000));
  warp->add_option("-o,--out", *out,
                   "Output video folder (--image) or folder of video folders named after the faces (--faces); empty "
                   "or new, or see --overwrite")
      ->required();
  AddOverwriteFlag(warp, *overwrite);
  warp->add_option("--frames", options->frames, "Frames per video")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000000));
  warp->add_option("--width", options->width, "Frame width")->capture_default_str()->check(IntegerIn(16, 8192));
  warp->add_option("--height", options->height, "Frame height")->capture_default_str()->check(IntegerIn(16, 8192));
  auto* eye_option = warp->add_option("--eye-distance", *eye_distance,
                                      "Outer-eye distance (points 37-46) at scale 1 in px, drawn per video uniformly "
                                      "in MIN,MAX (one value: fixed; "
                                      "0: use --face-share)")
                         ->capture_default_str()
                         ->check(NumberListIn(0, 10000, false, 1, 2));
  auto* share_option = warp->add_option("--face-share", options->face_share,
                                        "Landmark-box height / frame height at scale 1 (instead of --eye-distance)")
                           ->capture_default_str()
                           ->check(PositiveUpTo(1.5));
  auto* motion_option = warp->add_option("--motion", *motion,
                                         "Speed preset: gentle (mean landmark motion 0.02 eye distances per frame, "
                                         "webcam/300VW-like) or fast (0.09, "
                                         "peaks near 0.2)")
                            ->check(CLI::IsMember({"gentle", "fast"}))
                            ->capture_default_str();
  auto* mean_motion_option =
      warp->add_option(
              "--mean-motion", options->mean_motion,
              "Mean per-frame landmark motion in outer-eye distances (the path's time axis is rescaled to it exactly; "
              "0: the nominal rate of --min-period)")
          ->check(NumberIn(0, 1));
  mean_motion_option->excludes(motion_option);
  warp->add_option("--max-translation", options->max_translation, "Face-centre offset, share of the frame size")
      ->capture_default_str()
      ->check(NumberIn(0, 0.5));
  warp->add_option("--max-rotation-deg", options->max_rotation_deg, "In-plane rotation limit, degrees")
      ->capture_default_str()
      ->check(NumberIn(0, 180));
  warp->add_option("--max-scale-change", options->max_scale_change, "Scale within [1/(1+s), 1+s]")
      ->capture_default_str()
      ->check(NumberIn(0, 2));
  warp->add_option("--max-brightness-change", options->max_brightness_change, "Gain within [1-b, 1+b]")
      ->capture_default_str()
      ->check(NumberIn(0, 0.99));
  warp->add_option("--min-period", options->min_period_frames,
                   "Shortest motion period at the nominal rate, frames (the speed itself: --motion / --mean-motion)")
      ->capture_default_str()
      ->check(NumberIn(2, 1e6));
  warp->add_option("--noise-sigma", options->noise_sigma, "Additive Gaussian noise, grey levels (0: none)")
      ->capture_default_str()
      ->check(NumberIn(0, 64));
  warp->add_option("--pts-origin", options->pts_origin,
                   "Coordinate of the top-left pixel centre in the .pts files (iBUG: 1)")
      ->capture_default_str()
      ->check(NumberIn(-10, 10));
  warp->add_option("--border", *border,
                   "Fill beyond the photo: flipped-blur (the photo upside down, enlarged, blurred: no face copy), "
                   "reflect (mirrors the face into the frame) or replicate")
      ->capture_default_str();
  warp->add_flag("--png", options->png, "Write frames as PNG (lossless) instead of JPEG");
  warp->add_option("--jpeg-quality", options->jpeg_quality, "JPEG quality")
      ->capture_default_str()
      ->check(IntegerIn(1, 100));
  warp->add_option("--photo-extent", options->photo_extent,
                   "Show the photo only in a feathered ellipse this many times the landmark box around the face (other "
                   "faces of the crop stay out; 0: the whole crop)")
      ->capture_default_str()
      ->check(NumberIn(0, 10));
  warp->add_option("--seed", options->seed, "Random seed")->capture_default_str()->check(Seed());
  warp->add_flag("--holdout-only", options->holdout_only,
                 "With --faces: only the faces of the fixed hold-out that `gombf train --exclude-holdout` leaves out")
      ->needs(faces_option);
  warp->callback([=] {
    options->border = ParseWarpBorder(*border);
    const std::vector<std::string> eye = SplitCommaList(*eye_distance);
    GOMBF_CHECK(eye.size() == 1 || eye.size() == 2, "--eye-distance must be MIN,MAX, one value or 0, not '{}'",
                *eye_distance);
    std::vector<double> eye_px;
    for (const auto& item : eye) {
      try {
        size_t used = 0;
        eye_px.push_back(std::stod(item, &used));
        GOMBF_CHECK(used == item.size(), "");
      } catch (...) {
        Fail("--eye-distance: '{}' is not a number", item);
      }
    }
    options->min_eye_distance_px = eye_px.front();
    options->max_eye_distance_px = eye_px.back();
    if (share_option->count() > 0) {
      GOMBF_CHECK(eye_option->count() == 0 || options->max_eye_distance_px == 0,
                  "give --face-share or --eye-distance, not both (--eye-distance 0 uses --face-share)");
      options->min_eye_distance_px = options->max_eye_distance_px = 0;
    }
    if (mean_motion_option->count() == 0) options->mean_motion = MotionPreset(*motion);
    options->Validate();
    GOMBF_CHECK(!image->empty() || !faces->empty(), "give --image (one still) or --faces (a folder)");
    if (!image->empty()) {
      std::filesystem::path pts_path = *pts;
      if (pts_path.empty()) pts_path = std::filesystem::path(*image).replace_extension(".pts");
      PrepareOutputFolder(*out, "--out", *overwrite, WarpVideoOutputLayout(), {*image, pts_path});
      WriteWarpVideo(*image, pts_path, *out, *options);
      fmt::print("wrote {} frames to {}\n", options->frames, *out);
      return;
    }
    PrepareOutputFolder(*out, "--out", *overwrite, WarpVideosOutputLayout(), {*faces});
    const WarpFolderResult result = WriteWarpVideos(*faces, *out, *count, *options);
    fmt::print("wrote {} videos of {} frames to {}\n", result.videos.size(), options->frames, *out);
    if (!result.skipped_images.empty())
      fmt::print("skipped {} images without .pts (first: {})\n", result.skipped_images.size(),
                 result.skipped_images.front().string());
  });
});

}  // namespace

}  // namespace gombf::cli
