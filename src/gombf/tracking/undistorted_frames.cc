#include "gombf/tracking/undistorted_frames.h"

#include <fmt/format.h>

#include "gombf/core/error.h"
#include "gombf/geometry/undistortion.h"

namespace gombf {

namespace {

class UndistortedFrameSource : public FrameSource {
 public:
  UndistortedFrameSource(std::unique_ptr<FrameSource> source, const CameraSpec& spec)
      : source_(std::move(source)),
        undistorter_(spec, source_->FrameSize().width, source_->FrameSize().height),
        calibration_(spec.source) {}

  bool Next(Frame& frame) override {
    if (!source_->Next(distorted_)) return false;
    frame.index = distorted_.index;
    frame.number = distorted_.number;
    frame.timestamp_ms = distorted_.timestamp_ms;
    frame.file = distorted_.file;
    GOMBF_CHECK(distorted_.image_bgr.size() == source_->FrameSize(),
                "{}: frame {} is {}x{}, the first was {}x{} (undistortion needs one size)", source_->Description(),
                distorted_.index + 1, distorted_.image_bgr.cols, distorted_.image_bgr.rows, source_->FrameSize().width,
                source_->FrameSize().height);
    undistorter_.Apply(distorted_.image_bgr, frame.image_bgr);
    return true;
  }
  int64_t FrameCount() const override { return source_->FrameCount(); }
  double FramesPerSecond() const override { return source_->FramesPerSecond(); }
  cv::Size FrameSize() const override { return source_->FrameSize(); }
  std::string Description() const override {
    return fmt::format("{}, undistorted with {}", source_->Description(), calibration_);
  }

 private:
  std::unique_ptr<FrameSource> source_;
  FrameUndistorter undistorter_;
  std::string calibration_;
  Frame distorted_;
};

}  // namespace

std::unique_ptr<FrameSource> UndistortFrames(std::unique_ptr<FrameSource> source, const CameraSpec& spec) {
  return std::make_unique<UndistortedFrameSource>(std::move(source), spec);
}

}  // namespace gombf
