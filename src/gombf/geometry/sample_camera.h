// The camera a training sample (io/training_set.h) was labelled or rendered with, in both directions:
// the .gds stores the pinhole intrinsics field by field.
#pragma once

#include "gombf/geometry/camera.h"
#include "gombf/io/training_set.h"

namespace gombf {

PinholeCamera SampleCamera(const TrainingSample& sample);
void SetSampleCamera(const PinholeCamera& camera, TrainingSample& sample);

}  // namespace gombf
