#include "cli/tracker_options.h"

#include "cli/option_ranges.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <string>

#include "gombf/core/error.h"

namespace gombf::cli {

void AddTrackerOptions(CLI::App* command, TrackerOptions& options) {
  command->add_option("--starts", options.starts, "L: starts per frame (nearest training expressions)")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000));
  command
      ->add_option("--threshold", options.confidence_threshold,
                   "Confidence below which a frame fails and the face is re-detected")
      ->capture_default_str()
      ->check(NumberIn(0, 1));
  // Failure detection's ramps (tracking/failure_detection.h): confidence = min(spread score, appearance score).
  command
      ->add_option("--spread-good", options.failure.spread_good,
                   "Failure detection: starts' spread (outer-eye distances) at or below which the frame is fully "
                   "trusted")
      ->capture_default_str()
      ->check(NumberIn(0, 1));
  command
      ->add_option("--spread-bad", options.failure.spread_bad,
                   "Failure detection: starts' spread at or above which the spread score is 0")
      ->capture_default_str()
      ->check(NumberIn(0, 1));
  command
      ->add_option("--appearance-good", options.failure.appearance_good,
                   "Failure detection: correlation with the track's learnt face patch at or above which the frame "
                   "is fully trusted")
      ->capture_default_str()
      ->check(NumberIn(-1, 1));
  command
      ->add_option("--appearance-bad", options.failure.appearance_bad,
                   "Failure detection: correlation at or below which the appearance score is 0")
      ->capture_default_str()
      ->check(NumberIn(-1, 1));
  command
      ->add_option("--redetect-every", options.redetect_interval,
                   "While lost, run the face detector at most every K frames")
      ->capture_default_str()
      ->check(IntegerIn(1, 100000));
  command
      ->add_option("--redetect-max-interval", options.redetect_max_interval,
                   "While the face stays lost, each failed detection doubles the wait, up to this many frames "
                   "(at most --redetect-every: no back-off)")
      ->capture_default_str()
      ->check(IntegerIn(1, 100000));
  command
      ->add_option("--threads", options.threads,
                   "Threads for the L starts (0: all cores; 1 measured fastest on 2 cores)")
      ->capture_default_str()
      ->check(IntegerIn(0, kMaxThreads));
  command
      ->add_option("--velocity-damping", options.velocity_damping,
                   "Starts continue the last two frames' head motion times this (0: start at the last pose)")
      ->capture_default_str()
      ->check(NumberIn(0, 1));
  command->add_flag("--pose-spread", options.spread_starts_over_pose,
                    "Every other start at the last pose instead of the predicted one");
  command
      ->add_option("--verify-every", options.verify_every,
                   "Every N tracked frames, look for a face where the track is (0: never)")
      ->capture_default_str()
      ->check(IntegerIn(0, 100000));
  command
      ->add_option("--verify-misses", options.verify_misses,
                   "Drop the track after this many checks in a row without a face")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000));
  command
      ->add_option("--outlier-start-distance", options.outlier_start_distance,
                   "Starts whose landmarks lie further than this (outer-eye distances) from the starts' median "
                   "shape are left out of the frame's mean")
      ->capture_default_str()
      ->check(PositiveUpTo(100));
  command
      ->add_option("--starts-after-merge", options.starts_after_merge,
                   "Starts that go on after the merge stage (1: the agreeing mean alone; more: those nearest the "
                   "starts' median shape, averaged)")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000));
  command
      ->add_option("--merge-starts-after", options.merge_starts_after,
                   "Run the L starts through this many stages, then their agreeing mean through the rest (0: every "
                   "start through every stage, the paper)")
      ->capture_default_str()
      ->check(IntegerIn(0, 1000));
  CLI::Option* mirror_flag =
      command->add_flag("--mirror-track", options.mirror_track,
                        "A second track on the frames flipped left-right; where both agree the reported landmarks are "
                        "their mean (a second cascade per frame)");
  command->add_option("--mirror-starts", options.mirror_starts, "Starts of the mirrored track (0: as --starts)")
      ->capture_default_str()
      ->check(IntegerIn(0, 1000))
      ->needs(mirror_flag);
  command
      ->add_option("--mirror-max-disagreement", options.mirror_max_disagreement,
                   "Frames where the two tracks' landmarks differ by more than this (mean, outer-eye distances) "
                   "report the direct track's alone")
      ->capture_default_str()
      ->check(PositiveUpTo(10))
      ->needs(mirror_flag);
  command
      ->add_option("--identity-frames", options.identity_frames,
                   "Fit the identity jointly over the first N tracked frames (1: the first frame only)")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000));
  command
      ->add_option("--calibration-frames", options.calibration.frames,
                   "Per-person landmark calibration: dlib's landmarks also on this many tracked frames, and their "
                   "mean difference from the tracker's corrects every later frame (0: off)")
      ->capture_default_str()
      ->check(IntegerIn(0, 100000));
  command
      ->add_option("--calibration-weight", options.calibration.weight,
                   "Share of the calibration's measured difference that is applied")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  command
      ->add_option("--calibration-max-disagreement", options.calibration.max_disagreement,
                   "Calibration frames where dlib and the tracker differ by more than this (mean, outer-eye "
                   "distances) are left out: one of them is off the face")
      ->capture_default_str()
      ->check(PositiveUpTo(10));
}

namespace {
// A Haar contrast name (kHaarContrastNames) turned into the enum's number for CLI11 to store.
CLI::Validator HaarContrastName() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        for (const auto& entry : kHaarContrastNames)
          if (text == entry.name) {
            text = std::to_string(static_cast<int>(entry.value));
            return {};
          }
        return fmt::format("'{}' is not one of {{{}}}", text, EnumNameList(kHaarContrastNames));
      },
      "equalize|clahe|none");
}
}  // namespace

void AddFaceSearchOptions(CLI::App* command, FaceSearchOptions& options) {
  command
      ->add_flag("--hog,!--no-hog", options.hog,
                 "Face detection: when the Haar cascade finds no face, try dlib's HOG detector (frontal and "
                 "half-profile) on the whole frame before the rotated passes")
      ->capture_default_str();
  command
      ->add_flag("--verify-faces,!--no-verify-faces", options.verify,
                 "Face detection: keep a Haar box only when dlib's HOG detector confirms a face there")
      ->capture_default_str();
  command
      ->add_option("--verify-threshold", options.verify_threshold,
                   "HOG score above which a Haar box is confirmed (dlib's own threshold: 0)")
      ->capture_default_str()
      ->check(NumberIn(-2, 2));
  command
      ->add_option("--verify-size-ratio", options.verify_size_ratio,
                   "A Haar box is confirmed only by a HOG face within this factor of its expected size")
      ->capture_default_str()
      ->check(NumberIn(1.01, 2));
  command
      ->add_option("--verify-centre-fraction", options.verify_centre_fraction,
                   "... and with its centre within this fraction of the face's side of where the box puts it")
      ->capture_default_str()
      ->check(NumberIn(0.05, 1));
  command
      ->add_option("--coarse-verify-threshold", options.coarse_verify_threshold,
                   "HOG score above which a box of the down-scaled pass is confirmed (see --coarse-scale)")
      ->capture_default_str()
      ->check(NumberIn(-2, 2));
  command
      ->add_option("--hog-threshold", options.hog_threshold,
                   "HOG score above which the whole-frame HOG pass keeps a face (dlib's own threshold: 0)")
      ->capture_default_str()
      ->check(NumberIn(-2, 2));
  command
      ->add_option("--hog-min-face", options.hog_min_face_px,
                   "Smallest face box (px) the whole-frame HOG pass finds: the frame is scaled by 80 / this for it "
                   "(HOG's window is 80 px; above 80 it scans fewer pixels)")
      ->capture_default_str()
      ->check(NumberIn(30, 400));
  command
      ->add_option("--haar-contrast", options.detector.contrast,
                   "Face detection: the grey image's contrast before each Haar pass: equalize (the whole image's "
                   "histogram), clahe (8 × 8 tiles on their own) or none")
      ->transform(HaarContrastName())
      ->default_str(std::string(NameOf(kHaarContrastNames, options.detector.contrast)));
  command
      ->add_option("--coarse-scale", options.coarse_scale,
                   "Face detection without a hint: search the frame down-scaled by this first, then at full "
                   "resolution only for faces too small for it (1: one full-resolution pass, the paper's)")
      ->capture_default_str()
      ->check(NumberIn(0.2, 1));
}

namespace {
// A group name as a flag spells it: face_motion -> face-motion.
std::string FlagName(std::string_view group_name) {
  std::string name(group_name);
  std::ranges::replace(name, '_', '-');
  return name;
}
}  // namespace

CLI::Option* AddSmoothingOptions(CLI::App* command, bool& smooth, OutputSmoothingOptions& options) {
  CLI::Option* flag = command->add_flag(
      "--smooth", smooth,
      "Smooth the outputs over time (One Euro filter per channel: blendshapes, rotation, translation, landmarks; "
      "reset at every (re-)initialisation); off by default, as the paper does no post-processing");
  for (const SmoothingGroup& group : kSmoothingGroups) {
    const std::string name = FlagName(group.name);
    OneEuroParameters& parameters = options.*group.parameters;
    command
        ->add_option(fmt::format("--smooth-{}-min-cutoff", name), parameters.min_cutoff_hz,
                     fmt::format("With --smooth: {} cutoff (Hz) when still; lower = steadier, more lag", group.name))
        ->capture_default_str()
        ->check(PositiveUpTo(1000))
        ->needs(flag);
    command
        ->add_option(fmt::format("--smooth-{}-beta", name), parameters.beta,
                     fmt::format("With --smooth: {} cutoff increase (Hz) per {} per second of speed; higher = less lag "
                                 "when moving",
                                 group.name, group.speed_unit))
        ->capture_default_str()
        ->check(NumberIn(0, 1e6))
        ->needs(flag);
    command
        ->add_option(fmt::format("--smooth-{}-d-cutoff", name), parameters.derivative_cutoff_hz,
                     fmt::format("With --smooth: cutoff (Hz) of the {} speed estimate", group.name))
        ->capture_default_str()
        ->check(PositiveUpTo(1000))
        ->needs(flag);
    command
        ->add_option(
            fmt::format("--smooth-{}-predict", name), parameters.predict,
            fmt::format("With --smooth: filter the {} around a constant-velocity prediction (true/false)", group.name))
        ->capture_default_str()
        ->needs(flag);
  }
  return flag;
}

OutputSmoothingOptions ParseSmoothingVariant(const std::string& spec, const OutputSmoothingOptions& base) {
  OutputSmoothingOptions options = base;
  GOMBF_CHECK(!spec.empty(), "smoothing variant: empty (give GROUP=MIN_CUTOFF,BETA[,D_CUTOFF[,PREDICT]][;GROUP=...])");
  std::stringstream groups(spec);
  for (std::string item; std::getline(groups, item, ';');) {
    const size_t equals = item.find('=');
    GOMBF_CHECK(equals != std::string::npos,
                "smoothing variant '{}': '{}' is not GROUP=MIN_CUTOFF,BETA[,D_CUTOFF[,PREDICT]]", spec, item);
    const std::string group = item.substr(0, equals);
    const auto named = std::ranges::find(kSmoothingGroups, group, &SmoothingGroup::name);
    GOMBF_CHECK(
        named != kSmoothingGroups.end(),
        "smoothing variant '{}': unknown group '{}' (expression, rotation, translation, landmarks, face_motion)", spec,
        group);
    OneEuroParameters* parameters = &(options.*named->parameters);
    std::vector<double> values;
    std::stringstream numbers(item.substr(equals + 1));
    for (std::string number; std::getline(numbers, number, ',');) {
      char* end = nullptr;
      const double value = std::strtod(number.c_str(), &end);
      GOMBF_CHECK(!number.empty() && end == number.c_str() + number.size(),
                  "smoothing variant '{}': '{}' is not a number", spec, number);
      values.push_back(value);
    }
    GOMBF_CHECK(values.size() >= 2 && values.size() <= 4,
                "smoothing variant '{}': {} needs MIN_CUTOFF,BETA[,D_CUTOFF[,PREDICT]], got {} value(s)", spec, group,
                values.size());
    GOMBF_CHECK(values.size() < 4 || values[3] == 0 || values[3] == 1,
                "smoothing variant '{}': {} PREDICT must be 0 or 1, got {}", spec, group, values[3]);
    parameters->min_cutoff_hz = values[0];
    parameters->beta = values[1];
    if (values.size() >= 3) parameters->derivative_cutoff_hz = values[2];
    if (values.size() == 4) parameters->predict = values[3] == 1;
  }
  options.Validate();
  return options;
}

CLI::Validator SmoothingVariantSpec() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        try {
          ParseSmoothingVariant(value, {});
        } catch (const Error& e) {
          return e.what();
        }
        return {};
      },
      "GROUP=MIN_CUTOFF,BETA[,D_CUTOFF[,PREDICT]][;...]");
}

}  // namespace gombf::cli
