// The tracking options shared by `gombf track` and `gombf track-vs-dlib`, bound straight onto
// TrackerOptions (tracking/tracker.h), so both commands offer the same flags with the same defaults.
#pragma once

#include <CLI/CLI.hpp>

#include "gombf/fitting/face_search.h"
#include "gombf/tracking/tracker.h"

namespace gombf::cli {

// --starts, --threshold, --redetect-every, --threads, --velocity-damping, --pose-spread,
// --outlier-start-distance. `options` must outlive the command's parsing.
void AddTrackerOptions(CLI::App* command, TrackerOptions& options);

// The face search's choices a user may want to change (--hog/--no-hog, --verify-faces/--no-verify-faces,
// --verify-threshold), bound onto FaceSearchOptions (fitting/face_search.h).
void AddFaceSearchOptions(CLI::App* command, FaceSearchOptions& options);

}  // namespace gombf::cli
