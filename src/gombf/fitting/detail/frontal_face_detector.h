// dlib's HOG frontal face detector, decoded once per process. dlib::get_frontal_face_detector()
// entropy-decodes its built-in model on every call (about a second on a 2-core AVX2 machine, most of
// `gombf track`'s start-up before this): the face search copies this one instead, and
// tracking/tracking_resources.h decodes it on its own thread while the model and the tracker load.
#pragma once

#include <dlib/image_processing/frontal_face_detector.h>

#include <filesystem>

namespace gombf::detail {

// The decoded detector (equal to dlib::get_frontal_face_detector()); the first call decodes it, later
// calls (and calls from other threads while it decodes) wait for and share that one. Thread-safe.
const dlib::frontal_face_detector& SharedFrontalFaceDetector();

// What the shared one is made by: read from `cache_file` when it holds a valid cache (magic, version,
// CRC-32, dlib's deserialiser), else decoded by dlib and written there (atomically; empty path: no cache).
// A damaged cache is logged, decoded anew and replaced.
dlib::frontal_face_detector LoadFrontalFaceDetector(const std::filesystem::path& cache_file);
// The cache file used: $GOMBF_CACHE_DIR, else $XDG_CACHE_HOME/gombf, else ~/.cache/gombf.
std::filesystem::path FrontalFaceDetectorCacheFile();

}  // namespace gombf::detail
