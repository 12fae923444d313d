// `gombf track --smooth` / `--neutral-frames` / `--neutral` and `track-vs-dlib --smooth` end to end, on the
// procedural stand-ins (no shared data): option range errors (CLI11's exit codes, messages naming the option),
// the recorded rest face round trip, summary.json, and the smoothed benchmark column.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <fstream>
#include <nlohmann/json.hpp>

#include "gombf/io/pts.h"
#include "gombf/io/video_folder.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/model/model_file.h"
#include "testing/procedural_faces.h"
#include "gombf/regression/tracker_file.h"
#include "testing/procedural_video.h"
#include "gombf/tracking/neutral_calibration.h"
#include "gombf/tracking/output_smoothing.h"
#include "cli_run.h"
#include "test_support.h"

namespace gombf {
namespace {

using testing::RunGombf;

struct Files {
  std::filesystem::path dir, model, tracker, video;
};

// A procedural model and tracker, and a 300VW-style folder of the procedural face (imgs/ + annot/), so
// `--init-from-annotations` starts tracking without Haar/dlib.
const Files& SharedFiles() {
  static const Files files = [] {
    Files f;
    f.dir = testing::ScratchDir("cli_track_smoothing");
    const FaceModel model = testing::ProceduralFaceModel();
    f.model = f.dir / "face.gfm";
    f.tracker = f.dir / "t.gmbf";
    WriteFaceModel(f.model, model);
    WriteTrackerFile(f.tracker, testing::TrainTinyProceduralTracker(model, 30, 2));
    const int frames = 12;
    const auto video = testing::MakeProceduralVideo(model, LandmarkBasis(model), frames, 160, 120, 9);
    f.video = f.dir / "video";
    std::filesystem::create_directories(f.video / kFrameImagesFolder);
    std::filesystem::create_directories(f.video / kAnnotationFolder);
    for (int i = 0; i < frames; ++i) {
      cv::imwrite((f.video / kFrameImagesFolder / FrameFileName(i + 1, ".png")).string(), video.frames_bgr[i]);
      WritePts(f.video / kAnnotationFolder / FrameFileName(i + 1, ".pts"), video.truth_landmarks[i]);
    }
    return f;
  }();
  return files;
}

std::string Track(const std::string& out, const std::string& extra) {
  const Files& f = SharedFiles();
  return fmt::format("track {} --model {} --tracker {} --out {} --quiet --init-from-annotations {}", f.video.string(),
                     f.model.string(), f.tracker.string(), (f.dir / out).string(), extra);
}

nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(TrackSmoothingOptions, OutOfRangeValuesAreRefusedWhileParsing) {
  struct Case {
    std::string options, message;
  };
  const std::vector<Case> cases = {
      {"--smooth --smooth-landmarks-beta -1", "--smooth-landmarks-beta: -1 is not in [0, 1000000]"},
      {"--smooth --smooth-rotation-min-cutoff 0", "--smooth-rotation-min-cutoff: 0 is not in (0, 1000]"},
      {"--smooth --smooth-expression-d-cutoff nan",
       "--smooth-expression-d-cutoff: nan is not a finite number in (0, 1000]"},
      {"--smooth --smooth-translation-beta x", "--smooth-translation-beta: 'x' is not a number in [0, 1000000]"},
      {"--smooth --smooth-face-motion-d-cutoff 2000", "--smooth-face-motion-d-cutoff: 2000 is not in (0, 1000]"},
      {"--neutral-frames -1", "--neutral-frames: -1 is not in [0, 1000000]"},
  };
  for (const Case& c : cases) {
    const auto run = RunGombf(Track("range_out", c.options));
    EXPECT_EQ(run.status, 105) << c.options << "\n" << run.output;  // CLI11's validation error, before any work
    EXPECT_NE(run.output.find(c.message), std::string::npos) << c.options << "\n" << run.output;
    EXPECT_FALSE(std::filesystem::exists(SharedFiles().dir / "range_out")) << c.options;
  }
}

TEST(TrackSmoothingOptions, ParametersNeedTheirSwitch) {
  const auto without_smooth = RunGombf(Track("needs_out", "--smooth-landmarks-beta 1"));
  EXPECT_EQ(without_smooth.status, 107) << without_smooth.output;  // CLI11's RequiresError
  EXPECT_NE(without_smooth.output.find("--smooth-landmarks-beta requires --smooth"), std::string::npos)
      << without_smooth.output;
  const auto both = RunGombf(Track("needs_out", "--neutral-frames 3 --neutral x.json"));
  EXPECT_EQ(both.status, 108) << both.output;  // CLI11's ExcludesError
  const auto save_without_frames = RunGombf(Track("needs_out", "--neutral-save x.json"));
  EXPECT_EQ(save_without_frames.status, 107) << save_without_frames.output;
  const auto save_with_zero = RunGombf(Track("needs_out", "--neutral-frames 0 --neutral-save x.json"));
  EXPECT_EQ(save_with_zero.status, 1) << save_with_zero.output;
  EXPECT_NE(save_with_zero.output.find("--neutral-save needs --neutral-frames N"), std::string::npos)
      << save_with_zero.output;
}

TEST(TrackSmoothingOptions, ABadRestFaceFileIsNamedBeforeAnythingLoads) {
  const auto bad = SharedFiles().dir / "bad_neutral.json";
  std::ofstream(bad) << R"({"format": "gombf-neutral-face", "version": 7})";
  const auto run = RunGombf(Track("bad_neutral_out", "--neutral " + bad.string()));
  EXPECT_EQ(run.status, 1) << run.output;
  EXPECT_NE(run.output.find(bad.string() + ": version 7 is not supported (this gombf reads version 1)"),
            std::string::npos)
      << run.output;
  // Another model's names: named with the file after the model is read.
  const NeutralFace other{.expression_names = {"a", "b"}, .weights = Eigen::Vector2d(0.1, 0.2), .frames = 3};
  const auto other_file = SharedFiles().dir / "other_neutral.json";
  WriteNeutralFaceFile(other_file, other);
  const auto names = RunGombf(Track("other_neutral_out", "--neutral " + other_file.string()));
  EXPECT_EQ(names.status, 1) << names.output;
  EXPECT_NE(names.output.find(other_file.string() + ": the rest face has 2 expressions"), std::string::npos)
      << names.output;
}

TEST(TrackSmoothing, SmoothedCalibratedRunRecordsItsSettingsAndTheRestFaceRoundTrips) {
  const Files& f = SharedFiles();
  const auto neutral_file = f.dir / "me.json";
  const auto run = RunGombf(Track(
      "smoothed", "--smooth --smooth-landmarks-beta 3 --neutral-frames 4 --neutral-save " + neutral_file.string()));
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json summary = ReadJson(f.dir / "smoothed" / "summary.json");
  EXPECT_EQ(summary["smoothing"]["filter"], "one-euro");
  EXPECT_EQ(summary["smoothing"]["landmarks"]["beta"].get<double>(), 3.0);
  EXPECT_EQ(summary["smoothing"]["rotation"]["min_cutoff_hz"].get<double>(),
            OutputSmoothingOptions{}.rotation.min_cutoff_hz);
  EXPECT_EQ(summary["neutral"]["source"], "recorded");
  EXPECT_EQ(summary["neutral"]["frames_recorded"].get<int>(), 4);
  EXPECT_EQ(summary["neutral"]["saved_to"], neutral_file.string());
  const NeutralFace neutral = ReadNeutralFaceFile(neutral_file);
  EXPECT_EQ(neutral.frames, 4);
  EXPECT_EQ(neutral.expression_names, ReadFaceModel(f.model).expression_names);

  // Calibrated once: the saved rest face is read back.
  const auto again = RunGombf(Track("from_file", "--neutral " + neutral_file.string()));
  ASSERT_EQ(again.status, 0) << again.output;
  const nlohmann::json summary2 = ReadJson(f.dir / "from_file" / "summary.json");
  EXPECT_TRUE(summary2["smoothing"].is_null());
  EXPECT_EQ(summary2["neutral"]["source"], "file");

  // Without either, the summary says so.
  const auto raw = RunGombf(Track("raw", ""));
  ASSERT_EQ(raw.status, 0) << raw.output;
  const nlohmann::json summary3 = ReadJson(f.dir / "raw" / "summary.json");
  EXPECT_TRUE(summary3["smoothing"].is_null());
  EXPECT_TRUE(summary3["neutral"].is_null());
}

TEST(TrackSmoothing, TrackVsDlibScoresTheSmoothedResultsOfTheSameRun) {
  const Files& f = SharedFiles();
  const auto out = f.dir / "vs_dlib";
  const auto run = RunGombf(fmt::format(
      "track-vs-dlib {} --model {} --tracker {} --init-from-annotations --no-dlib --smooth --smooth-variant "
      "'landmarks=0.5,0' --smooth-variant 'face_motion=2,16,16,0' --out {}",
      f.video.string(), f.model.string(), f.tracker.string(), out.string()));
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json json = ReadJson(out / "comparison.json");
  const auto& pooled = json["pooled"];
  ASSERT_EQ(pooled.size(), 4u);
  EXPECT_EQ(pooled[0]["name"], "t");
  EXPECT_EQ(pooled[1]["name"], "t+smoothed");
  EXPECT_EQ(pooled[2]["name"], "t+landmarks=0.5:0");
  EXPECT_EQ(pooled[3]["name"], "t+face_motion=2:16:16:0");
  EXPECT_EQ(pooled[1]["smoothed_from"], "t");
  EXPECT_FALSE(pooled[0].contains("smoothed_from"));
  EXPECT_EQ(pooled[0]["error_66"]["with_result"], pooled[1]["error_66"]["with_result"]);  // same frames
  EXPECT_TRUE(pooled[0]["shake_66"].is_number());
  const auto bad =
      RunGombf(fmt::format("track-vs-dlib {} --model {} --tracker {} --smooth-variant 'landmarks=1' --out {}",
                           f.video.string(), f.model.string(), f.tracker.string(), out.string()));
  EXPECT_EQ(bad.status, 105) << bad.output;
  EXPECT_NE(
      bad.output.find(
          "smoothing variant 'landmarks=1': landmarks needs MIN_CUTOFF,BETA[,D_CUTOFF[,PREDICT]], got 1 value(s)"),
      std::string::npos)
      << bad.output;
}

TEST(TrackSmoothing, BadSmoothingVariantsAreRefusedWhileParsing) {
  const Files& f = SharedFiles();
  struct Case {
    std::string spec, message;
  };
  const std::vector<Case> cases = {
      {"face_motion=1,2,3,2", "smoothing variant 'face_motion=1,2,3,2': face_motion PREDICT must be 0 or 1, got 2"},
      {"eyes=1,2",
       "smoothing variant 'eyes=1,2': unknown group 'eyes' (expression, rotation, translation, landmarks, "
       "face_motion)"},
      {"landmarks=1,2,3,1,5",
       "smoothing variant 'landmarks=1,2,3,1,5': landmarks needs MIN_CUTOFF,BETA[,D_CUTOFF[,PREDICT]], got 5 value(s)"},
      {"face_motion=0,2", "smoothing: face_motion min_cutoff 0 Hz is not in (0, 1000]"},
      {"landmarks=1,x", "smoothing variant 'landmarks=1,x': 'x' is not a number"},
  };
  for (const Case& c : cases) {
    const auto run = RunGombf(fmt::format("track-vs-dlib {} --model {} --tracker {} --smooth-variant '{}' --out {}",
                                          f.video.string(), f.model.string(), f.tracker.string(), c.spec,
                                          (f.dir / "bad_variant").string()));
    EXPECT_EQ(run.status, 105) << c.spec << "\n" << run.output;
    EXPECT_NE(run.output.find(c.message), std::string::npos) << c.spec << "\n" << run.output;
  }
}

}  // namespace
}  // namespace gombf
