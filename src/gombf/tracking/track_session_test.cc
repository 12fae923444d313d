#include "gombf/tracking/track_session.h"

#include <gtest/gtest.h>

#include <fstream>

#include "testing/procedural_faces.h"
#include "testing/procedural_video.h"
#include "test_support.h"

namespace gombf {
namespace {

// Frames from memory, 25 fps.
class MemoryFrames : public FrameSource {
 public:
  explicit MemoryFrames(const std::vector<cv::Mat>& frames) : frames_(frames) {}
  bool Next(Frame& frame) override {
    if (next_ >= frames_.size()) return false;
    frame.index = static_cast<int64_t>(next_);
    frame.timestamp_ms = 40.0 * next_;
    frame.image_bgr = frames_[next_].clone();
    ++next_;
    return true;
  }
  int64_t FrameCount() const override { return static_cast<int64_t>(frames_.size()); }
  double FramesPerSecond() const override { return 25; }
  cv::Size FrameSize() const override { return frames_.front().size(); }
  std::string Description() const override { return "memory"; }

 private:
  const std::vector<cv::Mat>& frames_;
  size_t next_ = 0;
};

class RecordingSink : public FrameSink {
 public:
  void Consume(const FrameResult& result) override { results.push_back(result); }
  nlohmann::json Summary() const override { return {{"protocol", "recording"}, {"frames", results.size()}}; }
  std::vector<FrameResult> results;
};

std::vector<std::string> ReadLines(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Every sink gets every frame, in order, with the values the CSV row has; its summary lands in
// summary.json "streams".
TEST(TrackSession, EverySinkGetsTheFramesTheFilesGet) {
  const FaceModel model = testing::ProceduralFaceModel();
  const LandmarkBasis basis(model);
  const TrainedTracker trained = testing::TrainTinyProceduralTracker(model, 30, 2);
  const LandmarkFitter fitter(model, basis);
  // The face leaves the frame for frames 8..11 (0-based): lost frames reach the sinks too.
  const auto video =
      testing::MakeProceduralVideo(model, basis, 16, 160, 120, 9, [](int i) { return i >= 8 && i < 12; });
  FaceTracker tracker(model, basis, trained, testing::GroundTruthInitializer(video, fitter), {});
  MemoryFrames source(video.frames_bgr);
  RecordingSink first, second;
  TrackSessionOptions options;
  options.outputs.dir = testing::ScratchDir("track_session_sinks");
  options.quiet = true;
  options.sinks = {&first, &second};
  const TrackingSummary summary = RunTrackSession(source, tracker, model, options);

  ASSERT_EQ(first.results.size(), 16u);
  ASSERT_EQ(second.results.size(), 16u);
  const auto rows = ReadLines(options.outputs.dir / "tracking.csv");
  ASSERT_EQ(rows.size(), 17u);
  int64_t tracked = 0;
  for (size_t i = 0; i < first.results.size(); ++i) {
    const FrameResult& r = first.results[i];
    EXPECT_EQ(r.frame_number, static_cast<int64_t>(i + 1));
    EXPECT_DOUBLE_EQ(r.timestamp_ms, 40.0 * i);
    EXPECT_EQ(r.success, second.results[i].success);
    EXPECT_EQ(r.motion.flat(), second.results[i].motion.flat());
    // The CSV's third field is `success`.
    const std::string& row = rows[i + 1];
    const size_t a = row.find(',');
    const size_t b = row.find(',', a + 1);
    EXPECT_EQ(row.substr(b + 1, 1), r.success ? "1" : "0") << row;
    tracked += r.success;
  }
  EXPECT_EQ(tracked, summary.tracked);
  EXPECT_LT(tracked, 16);
  std::ifstream in(options.outputs.dir / "summary.json");
  const auto json = nlohmann::json::parse(in);
  ASSERT_EQ(json["streams"].size(), 2u);
  EXPECT_EQ(json["streams"][0]["protocol"], "recording");
  EXPECT_EQ(json["streams"][1]["frames"], 16);
}

}  // namespace
}  // namespace gombf
