// dlib's HOG frontal face detector, decoded once per process. dlib::get_frontal_face_detector()
// entropy-decodes its built-in model on every call (about a second on a 2-core AVX2 machine, most of
// `gombf track`'s start-up before this): the face search copies this one instead, and
// tracking/tracking_resources.h decodes it on its own thread while the model and the tracker load.
#pragma once

#include <dlib/image_processing/frontal_face_detector.h>

namespace gombf::detail {

// The decoded detector (equal to dlib::get_frontal_face_detector()); the first call decodes it, later
// calls (and calls from other threads while it decodes) wait for and share that one. Thread-safe.
const dlib::frontal_face_detector& SharedFrontalFaceDetector();

}  // namespace gombf::detail
