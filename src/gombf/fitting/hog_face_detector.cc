#include "gombf/fitting/hog_face_detector.h"

#include "gombf/fitting/detail/frontal_face_detector.h"

namespace gombf {

void PrepareHogFaceDetector() { detail::SharedFrontalFaceDetector(); }

}  // namespace gombf
