// One interface for every kind of frame input: a video file (anything OpenCV's ffmpeg backend reads),
// a folder of images (file-name order), or a live camera. Each frame carries its 0-based index, a
// timestamp and the BGR image.
//
// Broken input is an error, not an early end: a video whose first frame cannot be decoded fails at
// open, and one that ends before the frame count its container announces (a truncated or damaged
// file) throws from Next() naming the file and both counts, so a tracker never reports results for
// half a video as if it were all of it. A camera that cannot be opened, or that stops delivering,
// is an error too.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace gombf {

struct Frame {
  int64_t index = 0;  // 0-based position in the source
  // The frame's own number, what its outputs are named by: from the file name in an image folder whose
  // image names are all numbers (imgs/000123.jpg → 123), else index + 1. 0: not set (index + 1).
  int64_t number = 0;
  double timestamp_ms = 0;     // index / fps for files and folders; wall time since open for cameras
  cv::Mat image_bgr;           // CV_8UC3
  std::filesystem::path file;  // the image file (folder sources); empty for videos and cameras
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Fills `frame` and returns true, or returns false at the regular end. Throws gombf::Error when
  // the source breaks (see above).
  virtual bool Next(Frame& frame) = 0;
  // Frames the source announces: exact for folders, the container's count for videos, -1 for cameras.
  virtual int64_t FrameCount() const = 0;
  virtual double FramesPerSecond() const = 0;
  virtual cv::Size FrameSize() const = 0;  // of the first frame
  // "video /path/x.avi", "image folder /path", "camera 0" — for messages and reports.
  virtual std::string Description() const = 0;
};

std::unique_ptr<FrameSource> OpenVideoFile(const std::filesystem::path& path);
// The images directly inside `folder` (.jpg/.jpeg/.png/.bmp), sorted by file name. When every name is a
// number (000123.jpg) they are sorted and numbered by it (Frame::number), so a gap in the numbering
// stays a gap in the outputs; two files with the same number are refused. `fps` sets the timestamps.
std::unique_ptr<FrameSource> OpenImageFolder(const std::filesystem::path& folder, double fps = 30.0);

struct CameraOptions {
  int width = 640;
  int height = 480;
  double fps = 30.0;
};
std::unique_ptr<FrameSource> OpenCamera(int index, const CameraOptions& options = {});

// A spec from the command line: a non-negative integer opens that camera; a folder holding vid.avi
// opens the video; a folder holding imgs/ opens that image folder (both: the 300VW layout); any other
// folder opens as an image folder; anything else opens as a video file.
std::unique_ptr<FrameSource> OpenFrameSource(const std::string& spec, const CameraOptions& camera = {});

}  // namespace gombf
