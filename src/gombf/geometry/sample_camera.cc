#include "gombf/geometry/sample_camera.h"

namespace gombf {

PinholeCamera SampleCamera(const TrainingSample& sample) {
  PinholeCamera camera;
  camera.focal_length_px = sample.focal_length_px;
  camera.cx = sample.cx;
  camera.cy = sample.cy;
  camera.width = sample.width;
  camera.height = sample.height;
  return camera;
}

void SetSampleCamera(const PinholeCamera& camera, TrainingSample& sample) {
  sample.focal_length_px = camera.focal_length_px;
  sample.cx = camera.cx;
  sample.cy = camera.cy;
  sample.width = camera.width;
  sample.height = camera.height;
}

}  // namespace gombf
