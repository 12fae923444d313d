// A frame source whose frames have their lens distortion removed (geometry/undistortion.h) before the
// tracker sees them; everything downstream (landmarks, overlay, meshes) is in the undistorted frames.
#pragma once

#include <memory>

#include "gombf/geometry/camera.h"
#include "gombf/io/frame_source.h"

namespace gombf {

// Fails naming the spec's source when it has no distortion coefficients or does not fit the frames.
std::unique_ptr<FrameSource> UndistortFrames(std::unique_ptr<FrameSource> source, const CameraSpec& spec);

}  // namespace gombf
