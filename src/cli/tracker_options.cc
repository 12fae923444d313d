#include "cli/tracker_options.h"

#include "cli/option_ranges.h"

namespace gombf::cli {

void AddTrackerOptions(CLI::App* command, TrackerOptions& options) {
  command->add_option("--starts", options.starts, "L: starts per frame (nearest training expressions)")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000));
  command->add_option("--threshold", options.confidence_threshold,
                      "Confidence below which a frame fails and the face is re-detected")
      ->capture_default_str()
      ->check(NumberIn(0, 1));
  command->add_option("--redetect-every", options.redetect_interval,
                      "While lost, run the face detector at most every K frames")
      ->capture_default_str()
      ->check(IntegerIn(1, 100000));
  command->add_option("--redetect-max-interval", options.redetect_max_interval,
                      "While the face stays lost, each failed detection doubles the wait, up to this many frames "
                      "(at most --redetect-every: no back-off)")
      ->capture_default_str()
      ->check(IntegerIn(1, 100000));
  command->add_option("--threads", options.threads, "Threads for the L starts (0: all cores; 1 measured fastest on 2 cores)")
      ->capture_default_str()
      ->check(IntegerIn(0, kMaxThreads));
  command->add_option("--velocity-damping", options.velocity_damping,
                      "Starts continue the last two frames' head motion times this (0: start at the last pose)")
      ->capture_default_str()
      ->check(NumberIn(0, 1));
  command->add_flag("--pose-spread", options.spread_starts_over_pose,
                    "Every other start at the last pose instead of the predicted one");
  command->add_option("--verify-every", options.verify_every,
                      "Every N tracked frames, look for a face where the track is (0: never)")
      ->capture_default_str()
      ->check(IntegerIn(0, 100000));
  command->add_option("--verify-misses", options.verify_misses,
                      "Drop the track after this many checks in a row without a face")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000));
  command->add_option("--outlier-start-distance", options.outlier_start_distance,
                      "Starts whose landmarks lie further than this (outer-eye distances) from the starts' median "
                      "shape are left out of the frame's mean")
      ->capture_default_str()
      ->check(PositiveUpTo(100));
}

void AddFaceSearchOptions(CLI::App* command, FaceSearchOptions& options) {
  command->add_flag("--hog,!--no-hog", options.hog,
                    "Face detection: when the Haar cascade finds no face, try dlib's HOG detector (frontal and "
                    "half-profile) on the whole frame before the rotated passes")
      ->capture_default_str();
  command->add_flag("--verify-faces,!--no-verify-faces", options.verify,
                    "Face detection: keep a Haar box only when dlib's HOG detector confirms a face there")
      ->capture_default_str();
  command->add_option("--verify-threshold", options.verify_threshold,
                      "HOG score above which a Haar box is confirmed (dlib's own threshold: 0)")
      ->capture_default_str()
      ->check(NumberIn(-2, 2));
}

}  // namespace gombf::cli
