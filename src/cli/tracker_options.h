// The tracking options shared by `gombf track` and `gombf track-vs-dlib`, bound straight onto
// TrackerOptions (tracking/tracker.h), so both commands offer the same flags with the same defaults.
#pragma once

#include <CLI/CLI.hpp>

#include "gombf/tracking/tracker.h"

namespace gombf::cli {

// --starts, --threshold, --redetect-every, --threads, --velocity-damping, --pose-spread,
// --outlier-start-distance. `options` must outlive the command's parsing.
void AddTrackerOptions(CLI::App* command, TrackerOptions& options);

}  // namespace gombf::cli
