#include "gombf/io/frame_source.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <charconv>
#include <vector>

#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"
#include "gombf/core/stopwatch.h"
#include "gombf/io/image_io.h"
#include "gombf/io/video_folder.h"

namespace gombf {

namespace {

// Only 8-bit BGR leaves a source; gray or BGRA inputs are converted here once.
cv::Mat ToBgr(const cv::Mat& image) {
  GOMBF_CHECK(image.depth() == CV_8U, "frame has pixel depth {} (expected 8-bit)", image.depth());
  if (image.channels() == 3) return image;
  cv::Mat bgr;
  if (image.channels() == 1)
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  else if (image.channels() == 4)
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  else
    Fail("frame has {} channels (expected 1, 3 or 4)", image.channels());
  return bgr;
}

// A source over a cv::VideoCapture (video files and cameras): the first frame is decoded when the source
// opens, so one that cannot deliver fails before any work, and Next() hands that frame out first.
class CaptureSource : public FrameSource {
 public:
  bool Next(Frame& frame) final {
    cv::Mat image;
    if (!first_frame_.empty()) {
      image = std::move(first_frame_);
      first_frame_.release();
    } else if (!ReadFrame(image)) {
      return false;
    }
    frame.index = read_;
    frame.timestamp_ms = TimestampMs();
    frame.image_bgr = ToBgr(image);
    frame.file.clear();
    ++read_;
    return true;
  }
  double FramesPerSecond() const override { return fps_; }
  cv::Size FrameSize() const override { return size_; }

 protected:
  // The capture's next frame after the first: false at the end of the source (or throws, naming it).
  virtual bool ReadFrame(cv::Mat& image) = 0;
  // The timestamp of frame `read_`.
  virtual double TimestampMs() const = 0;
  void SetFirstFrame(cv::Mat first) {
    size_ = first.size();
    first_frame_ = std::move(first);
  }

  cv::VideoCapture capture_;
  int64_t read_ = 0;  // frames handed out
  double fps_ = 25.0;

 private:
  cv::Mat first_frame_;
  cv::Size size_;
};

class VideoFileSource final : public CaptureSource {
 public:
  explicit VideoFileSource(const std::filesystem::path& path) : path_(path) {
    CheckReadableFile(path, "video");
    // ffmpeg only: it reads every common container, and OpenCV's other backends (GStreamer, image
    // sequences) would misread a damaged file and flood the log while failing.
    capture_.open(path.string(), cv::CAP_FFMPEG);
    GOMBF_CHECK(capture_.isOpened(), "{}: cannot open video (not a format OpenCV/ffmpeg reads, or damaged)",
                path.string());
    frame_count_ = static_cast<int64_t>(capture_.get(cv::CAP_PROP_FRAME_COUNT));
    if (frame_count_ <= 0) frame_count_ = -1;
    fps_ = capture_.get(cv::CAP_PROP_FPS);
    if (!(fps_ > 0 && fps_ < 1000)) fps_ = 25.0;
    cv::Mat first;
    bool ok = false;
    try {
      ok = capture_.read(first);
    } catch (const cv::Exception& e) {
      Fail("{}: the first frame cannot be decoded: {}", path.string(), e.what());
    }
    GOMBF_CHECK(ok && !first.empty(), "{}: the first frame cannot be decoded (the container announces {} frames)",
                path.string(), frame_count_);
    SetFirstFrame(std::move(first));
  }

  int64_t FrameCount() const override { return frame_count_; }
  std::string Description() const override { return "video " + path_.string(); }

 private:
  bool ReadFrame(cv::Mat& image) override {
    bool ok = false;
    try {
      ok = capture_.read(image);
    } catch (const cv::Exception& e) {
      Fail("{}: decoding frame {} failed: {}", path_.string(), read_, e.what());
    }
    if (ok && !image.empty()) return true;
    // Containers without a stored count (Matroska, raw streams) make OpenCV estimate it from
    // duration × fps, which can overstate it by a few frames; a real truncation loses far more.
    const int64_t tolerance = std::max<int64_t>(2, frame_count_ / 50);
    GOMBF_CHECK(frame_count_ < 0 || read_ >= frame_count_ - tolerance,
                "{}: truncated or damaged video: the container announces {} frames but only {} could be read",
                path_.string(), frame_count_, read_);
    return false;
  }
  double TimestampMs() const override { return static_cast<double>(read_) * 1000.0 / fps_; }

  std::filesystem::path path_;
  int64_t frame_count_ = -1;
};

class ImageFolderSource final : public FrameSource {
 public:
  ImageFolderSource(const std::filesystem::path& folder, double fps) : folder_(folder), fps_(fps) {
    CheckReadableFolder(folder, "image folder");
    GOMBF_CHECK(fps > 0, "{}: frame rate must be positive, got {}", folder.string(), fps);
    for (const auto& entry : std::filesystem::directory_iterator(folder))
      if (entry.is_regular_file() && HasImageExtension(entry.path())) files_.push_back(entry.path());
    std::sort(files_.begin(), files_.end(),
              [](const auto& a, const auto& b) { return a.filename().string() < b.filename().string(); });
    GOMBF_CHECK(!files_.empty(), "{}: no images (.jpg/.jpeg/.png/.bmp) in the folder", folder.string());
    NumberByFileName();
    first_ = ReadImage(files_.front());
    size_ = first_.size();
  }

  bool Next(Frame& frame) override {
    if (next_ >= files_.size()) return false;
    cv::Mat image = next_ == 0 && !first_.empty() ? std::move(first_) : ReadImage(files_[next_]);
    first_.release();
    frame.index = static_cast<int64_t>(next_);
    frame.number = numbers_.empty() ? frame.index + 1 : numbers_[next_];
    frame.timestamp_ms = static_cast<double>(next_) * 1000.0 / fps_;
    frame.image_bgr = ToBgr(image);
    frame.file = files_[next_];
    ++next_;
    return true;
  }
  int64_t FrameCount() const override { return static_cast<int64_t>(files_.size()); }
  double FramesPerSecond() const override { return fps_; }
  cv::Size FrameSize() const override { return size_; }
  std::string Description() const override { return "image folder " + folder_.string(); }

 private:
  // All names numeric (the 300VW layout): frames in number order, each numbered by its name. Otherwise
  // (any other name) numbered by position.
  void NumberByFileName() {
    std::vector<std::pair<int64_t, std::filesystem::path>> numbered;
    for (const auto& file : files_) {
      const auto number = FrameNumberFromFileName(file);
      if (!number) return;
      numbered.emplace_back(*number, file);
    }
    std::stable_sort(numbered.begin(), numbered.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (size_t i = 0; i + 1 < numbered.size(); ++i)
      GOMBF_CHECK(numbered[i].first != numbered[i + 1].first, "{}: two images for frame {}: {} and {}",
                  folder_.string(), numbered[i].first, numbered[i].second.filename().string(),
                  numbered[i + 1].second.filename().string());
    files_.clear();
    for (auto& [number, file] : numbered) {
      numbers_.push_back(number);
      files_.push_back(std::move(file));
    }
  }

  std::filesystem::path folder_;
  std::vector<int64_t> numbers_;  // per file when numbered by name, else empty
  double fps_;
  std::vector<std::filesystem::path> files_;
  size_t next_ = 0;
  cv::Mat first_;
  cv::Size size_;
};

class CameraSource final : public CaptureSource {
 public:
  CameraSource(int index, const CameraOptions& options) : index_(index) {
    GOMBF_CHECK(index >= 0, "camera index must be non-negative, got {}", index);
#ifdef __linux__
    // V4L2 directly: the generic path tries GStreamer first, which is slower to fail and noisier.
    capture_.open(index, cv::CAP_V4L2);
#else
    capture_.open(index, cv::CAP_ANY);
#endif
    GOMBF_CHECK(capture_.isOpened(), "camera {}: cannot be opened (no such device, no permission, or in use)", index);
    capture_.set(cv::CAP_PROP_FRAME_WIDTH, options.width);
    capture_.set(cv::CAP_PROP_FRAME_HEIGHT, options.height);
    capture_.set(cv::CAP_PROP_FPS, options.fps);
    fps_ = capture_.get(cv::CAP_PROP_FPS);
    if (!(fps_ > 0)) fps_ = options.fps;
    cv::Mat first;
    GOMBF_CHECK(capture_.read(first) && !first.empty(), "camera {}: opened but delivers no frames", index);
    SetFirstFrame(std::move(first));
    clock_.Restart();
  }

  int64_t FrameCount() const override { return -1; }
  std::string Description() const override { return "camera " + std::to_string(index_); }

 private:
  bool ReadFrame(cv::Mat& image) override {
    GOMBF_CHECK(capture_.read(image) && !image.empty(), "camera {}: stopped delivering frames after {}", index_, read_);
    return true;
  }
  double TimestampMs() const override { return clock_.WallMilliseconds(); }

  int index_;
  Stopwatch clock_;
};

}  // namespace

std::unique_ptr<FrameSource> OpenVideoFile(const std::filesystem::path& path) {
  return std::make_unique<VideoFileSource>(path);
}

std::unique_ptr<FrameSource> OpenImageFolder(const std::filesystem::path& folder, double fps) {
  return std::make_unique<ImageFolderSource>(folder, fps);
}

std::unique_ptr<FrameSource> OpenCamera(int index, const CameraOptions& options) {
  return std::make_unique<CameraSource>(index, options);
}

std::unique_ptr<FrameSource> OpenFrameSource(const std::string& spec, const CameraOptions& camera) {
  GOMBF_CHECK(!spec.empty(), "empty input: give a video file, an image folder or a camera index");
  int index = -1;
  const auto result = std::from_chars(spec.data(), spec.data() + spec.size(), index);
  if (result.ec == std::errc() && result.ptr == spec.data() + spec.size() && !std::filesystem::exists(spec))
    return OpenCamera(index, camera);
  const std::filesystem::path path(spec);
  if (std::filesystem::is_directory(path)) {
    if (std::filesystem::is_regular_file(path / "vid.avi")) return OpenVideoFile(path / "vid.avi");
    if (std::filesystem::is_directory(path / "imgs")) return OpenImageFolder(path / "imgs", camera.fps);
    return OpenImageFolder(path, camera.fps);
  }
  return OpenVideoFile(path);
}

}  // namespace gombf
