// dlib's HOG frontal face detector, which the face search (face_search.h: the HOG pass and the
// verification of every Haar box) copies from one decoded per process (detail/frontal_face_detector.h).
// Decoding it takes most of a second; a caller that knows a face search is coming can have it done ahead,
// on a thread of its choice, without dlib's types.
#pragma once

namespace gombf {

// Decodes the process-wide detector now unless that is done (or under way on another thread: then waits
// for it). Thread-safe; later face searches reuse it.
void PrepareHogFaceDetector();

}  // namespace gombf
