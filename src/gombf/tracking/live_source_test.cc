// Issue 13 class 8: a live source (FrameCount -1, like a camera) that stops delivering frames mid-run
// ends the session cleanly: the error is re-thrown after every output is closed, summary.json records it
// ("source_error", "complete": false), and tracking.csv holds one well-formed row per frame delivered.
// The camera source itself throws this error when a read fails, which OpenCV's V4L2 backend does after
// its select() timeout (10 s, OPENCV_VIDEOIO_V4L_SELECT_TIMEOUT) when a device stops sending.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "gombf/core/error.h"
#include "testing/procedural_faces.h"
#include "testing/procedural_video.h"
#include "gombf/tracking/track_session.h"
#include "error_message.h"
#include "test_support.h"

namespace gombf {
namespace {

// Delivers `frames` frames, then fails the way CameraSource does when the device stops; or, with
// `stop_with_error` false, ends like a stream whose sender closed it.
class StoppingLiveSource : public FrameSource {
 public:
  StoppingLiveSource(const std::vector<cv::Mat>& frames, bool stop_with_error)
      : frames_(frames), stop_with_error_(stop_with_error) {}
  bool Next(Frame& frame) override {
    if (next_ >= frames_.size()) {
      if (stop_with_error_) Fail("camera 7: stopped delivering frames after {}", next_);
      return false;
    }
    frame.index = static_cast<int64_t>(next_);
    frame.number = 0;
    frame.timestamp_ms = 33.3 * static_cast<double>(next_);
    frame.image_bgr = frames_[next_].clone();
    ++next_;
    return true;
  }
  int64_t FrameCount() const override { return -1; }  // live: no end announced
  double FramesPerSecond() const override { return 30; }
  cv::Size FrameSize() const override { return frames_.front().size(); }
  std::string Description() const override { return "camera 7"; }

 private:
  const std::vector<cv::Mat>& frames_;
  bool stop_with_error_;
  size_t next_ = 0;
};

size_t CsvRows(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  size_t lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  return lines - 1;
}

TEST(LiveSource, ACameraThatStopsDeliveringEndsTheSessionCleanly) {
  const FaceModel model = testing::ProceduralFaceModel();
  const LandmarkBasis basis(model);
  const TrainedTracker trained = testing::TrainTinyProceduralTracker(model, 30, 2);
  const LandmarkFitter fitter(model, basis);
  const auto video = testing::MakeProceduralVideo(model, basis, 12, 160, 120, 5, [](int) { return false; });
  for (const bool with_error : {true, false}) {
    FaceTracker tracker(model, basis, trained, testing::GroundTruthInitializer(video, fitter), {});
    StoppingLiveSource source(video.frames_bgr, with_error);
    TrackSessionOptions options;
    options.outputs.dir = testing::ScratchDir(with_error ? "live_stops" : "live_closes");
    options.quiet = true;
    options.prefetch_frames = 1;  // as for a camera
    const std::string message = testing::ErrorMessageOf([&] { RunTrackSession(source, tracker, model, options); });
    std::ifstream summary_file(options.outputs.dir / "summary.json");
    const nlohmann::json summary = nlohmann::json::parse(summary_file);
    EXPECT_EQ(summary["frames"], 12);
    EXPECT_EQ(CsvRows(options.outputs.dir / "tracking.csv"), 12u);
    if (with_error) {
      EXPECT_EQ(message, "camera 7: stopped delivering frames after 12");
      EXPECT_EQ(summary["source_error"], "camera 7: stopped delivering frames after 12");
      EXPECT_EQ(summary["complete"], false);
    } else {
      EXPECT_EQ(message, "(no error)");
      EXPECT_FALSE(summary.contains("source_error"));
      EXPECT_EQ(summary["complete"], true);
    }
  }
}

}  // namespace
}  // namespace gombf
