// The camera options shared by the commands that look at real images (track, label, fit):
// --focal, --principal-point, --calibration (and for track --undistort). Unset, the developers' default camera is used
// (f = 1000 px at 640 px width, scaled with the width; principal point at the image centre).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "gombf/geometry/camera.h"

namespace gombf::cli {

struct CameraArgs {
  std::string focal_length_px;    // pixels; empty: not given
  std::string principal_point;    // "X,Y" in pixels; empty: not given
  std::string calibration;        // OpenCV calibration file; empty: none
  bool undistort = false;         // remove the calibration's lens distortion from the frames (track)
  bool offers_undistort = false;  // set by AddCameraOptions: the command has --undistort

  // Fails naming the option for a malformed value or a file that cannot be read.
  CameraSpec Spec() const;
};

// `with_undistort`: also offer --undistort (commands that read frames through a FrameSource).
void AddCameraOptions(CLI::App* command, CameraArgs& args, bool with_undistort = false);

}  // namespace gombf::cli
