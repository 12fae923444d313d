// The tracking options shared by `gombf track` and `gombf track-vs-dlib`, bound straight onto
// TrackerOptions (tracking/tracker.h), so both commands offer the same flags with the same defaults.
#pragma once

#include <CLI/CLI.hpp>

#include "gombf/fitting/face_search.h"
#include "gombf/tracking/output_smoothing.h"
#include "gombf/tracking/tracker.h"

namespace gombf::cli {

// --starts, --threshold, --redetect-every, --threads, --velocity-damping, --pose-spread,
// --outlier-start-distance. `options` must outlive the command's parsing.
void AddTrackerOptions(CLI::App* command, TrackerOptions& options);

// The face search's choices a user may want to change (--hog/--no-hog, --verify-faces/--no-verify-faces,
// --verify-threshold), bound onto FaceSearchOptions (fitting/face_search.h).
void AddFaceSearchOptions(CLI::App* command, FaceSearchOptions& options);

// --smooth (off by default) and its One Euro parameters per channel group (kSmoothingGroups),
// --smooth-{expression,rotation,translation,landmarks,face-motion}-{min-cutoff,beta,d-cutoff,predict}, bound
// onto `options` (tracking/output_smoothing.h);
// a parameter without --smooth is refused (CLI11's "requires"). Returns the --smooth option.
CLI::Option* AddSmoothingOptions(CLI::App* command, bool& smooth, OutputSmoothingOptions& options);

// One smoothing variant for `track-vs-dlib --smooth-variant`:
// "GROUP=MIN_CUTOFF,BETA[,D_CUTOFF[,PREDICT]][;GROUP=...]" with GROUP one of expression, rotation,
// translation, landmarks, face_motion and PREDICT 0 or 1; the groups and values not named keep `base`.
// Named after the spec (commas as ':'). Fails (gombf::Error) naming the spec and what is wrong.
OutputSmoothingOptions ParseSmoothingVariant(const std::string& spec, const OutputSmoothingOptions& base);
// The same check as a CLI11 validator (exit 105 at parse time).
CLI::Validator SmoothingVariantSpec();

}  // namespace gombf::cli
