// `gombf track` end to end on inputs that must not crash or hang it: a video without a face, an
// unreadable file, a truncated video, a camera that cannot be opened, --show without a display, an
// interrupt. Model and tracker are the procedural stand-ins (regression/procedural_faces.h), so the
// test needs no shared data and runs in seconds.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "gombf/model/model_file.h"
#include "gombf/regression/procedural_faces.h"
#include "gombf/regression/tracker_file.h"
#include "gombf/tracking/detail/procedural_video.h"
#include "cli_run.h"
#include "test_support.h"

namespace gombf {
namespace {

using CliRun = testing::CliResult;
CliRun RunCli(const std::string& arguments, const std::string& environment = "") {
  return testing::RunGombf(arguments, environment);
}

std::vector<std::string> ReadLines(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

size_t Fields(const std::string& line) { return std::count(line.begin(), line.end(), ',') + 1; }

// Every row has the header's column count and the frame numbers run 1, 2, 3, …
void ExpectWellFormedCsv(const std::filesystem::path& csv, size_t expected_rows) {
  const auto lines = ReadLines(csv);
  ASSERT_EQ(lines.size(), expected_rows + 1) << csv;
  for (size_t r = 1; r < lines.size(); ++r) {
    EXPECT_EQ(Fields(lines[r]), Fields(lines[0])) << "row " << r;
    EXPECT_EQ(lines[r].substr(0, lines[r].find(',')), std::to_string(r));
  }
}

// A scene without a face: a smooth gradient with a slowly moving grey block and light noise.
void WriteFacelessVideo(const std::filesystem::path& path, int frames, int width = 160, int height = 120) {
  cv::VideoWriter writer(path.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(width, height));
  ASSERT_TRUE(writer.isOpened()) << path;
  cv::RNG rng(3);
  for (int f = 0; f < frames; ++f) {
    cv::Mat frame(height, width, CV_8UC3);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) frame.at<cv::Vec3b>(y, x) = cv::Vec3b(60 + x / 2, 80 + y / 2, 120);
    cv::rectangle(frame, cv::Rect(10 + f % 100, 30, 30, 40), cv::Scalar(90, 90, 90), cv::FILLED);
    cv::Mat noise(frame.size(), CV_8UC3);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 8);
    frame += noise;
    writer.write(frame);
  }
}

struct Files {
  std::filesystem::path dir, model, tracker;
};

const Files& SharedFiles() {
  static const Files files = [] {
    Files f;
    f.dir = testing::ScratchDir("cli_track");
    const FaceModel model = ProceduralFaceModel();
    f.model = f.dir / "face.gfm";
    f.tracker = f.dir / "t.gmbf";
    WriteFaceModel(f.model, model);
    WriteTrackerFile(f.tracker, detail::TrainTinyProceduralTracker(model, 30, 2));
    return f;
  }();
  return files;
}

std::string Common(const std::filesystem::path& out) {
  const Files& f = SharedFiles();
  return fmt::format("--model {} --tracker {} --out {} --quiet", f.model.string(), f.tracker.string(), out.string());
}

TEST(TrackCommand, AVideoWithoutAFaceMarksEveryFrameAndExitsWith3) {
  const Files& f = SharedFiles();
  const auto video = f.dir / "noface.avi";
  WriteFacelessVideo(video, 30);
  const auto out = f.dir / "noface_out";
  const CliRun run = RunCli(fmt::format("track {} {} --redetect-every 5", video.string(), Common(out)));
  EXPECT_EQ(run.status, 3) << run.output;
  EXPECT_NE(run.output.find("no face was tracked in any of the 30 frames"), std::string::npos) << run.output;
  ExpectWellFormedCsv(out / "tracking.csv", 30);
  const auto lines = ReadLines(out / "tracking.csv");
  for (size_t r = 1; r < lines.size(); ++r) EXPECT_NE(lines[r].find(",0,"), std::string::npos) << lines[r];  // success = 0
  std::ifstream summary_file(out / "summary.json");
  const auto summary = nlohmann::json::parse(summary_file);
  EXPECT_EQ(summary["frames"], 30);
  EXPECT_EQ(summary["tracked"], 0);
  EXPECT_EQ(summary["detection_attempts"], 6);  // frames 1, 6, …, 26: every 5 frames while lost
  EXPECT_TRUE(std::filesystem::is_empty(out / "landmarks"));
  EXPECT_FALSE(std::filesystem::exists(out / "identity.json"));
}

TEST(TrackCommand, AnUnreadableFileIsAClearError) {
  const Files& f = SharedFiles();
  const auto bad = f.dir / "garbage.mp4";
  {
    std::ofstream out(bad, std::ios::binary);
    for (int i = 0; i < 5000; ++i) out.put(static_cast<char>((i * 7919) & 0xff));
  }
  const CliRun run = RunCli(fmt::format("track {} {}", bad.string(), Common(f.dir / "garbage_out")));
  EXPECT_EQ(run.status, 1) << run.output;
  EXPECT_NE(run.output.find("garbage.mp4"), std::string::npos) << run.output;
  const CliRun missing = RunCli(fmt::format("track {} {}", (f.dir / "nope.avi").string(), Common(f.dir / "x")));
  EXPECT_EQ(missing.status, 1) << missing.output;
  EXPECT_NE(missing.output.find("nope.avi"), std::string::npos) << missing.output;
}

TEST(TrackCommand, ATruncatedVideoKeepsAWellFormedCsvUpToTheLastFrameRead) {
  const Files& f = SharedFiles();
  const auto full = f.dir / "full.avi";
  WriteFacelessVideo(full, 60);
  const auto cut = f.dir / "cut.avi";
  std::filesystem::copy_file(full, cut, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(cut, std::filesystem::file_size(full) / 2);
  const auto out = f.dir / "cut_out";
  const CliRun run = RunCli(fmt::format("track {} {}", cut.string(), Common(out)));
  EXPECT_EQ(run.status, 1) << run.output;
  EXPECT_NE(run.output.find("truncated"), std::string::npos) << run.output;
  const auto lines = ReadLines(out / "tracking.csv");
  ASSERT_GE(lines.size(), 2u);
  EXPECT_LT(lines.size(), 61u);
  ExpectWellFormedCsv(out / "tracking.csv", lines.size() - 1);
  std::ifstream summary_file(out / "summary.json");
  const auto summary = nlohmann::json::parse(summary_file);
  EXPECT_TRUE(summary.contains("source_error"));
}

TEST(TrackCommand, ACameraThatCannotBeOpenedFailsQuickly) {
  const Files& f = SharedFiles();
  const auto start = std::chrono::steady_clock::now();
  const CliRun run = RunCli(fmt::format("track --camera 63 {}", Common(f.dir / "camera_out")));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(run.status, 1) << run.output;
  EXPECT_NE(run.output.find("camera 63"), std::string::npos) << run.output;
  EXPECT_LT(seconds, 30.0);
}

TEST(TrackCommand, OptionMistakesAreNamed) {
  const Files& f = SharedFiles();
  const auto video = f.dir / "short.avi";
  WriteFacelessVideo(video, 3);
  const CliRun show = RunCli(fmt::format("track {} {} --show", video.string(), Common(f.dir / "show_out")),
                             "env -u DISPLAY -u WAYLAND_DISPLAY");
  EXPECT_EQ(show.status, 1) << show.output;
  EXPECT_NE(show.output.find("needs a display"), std::string::npos) << show.output;
  const CliRun both = RunCli(fmt::format("track {} --camera 0 {}", video.string(), Common(f.dir / "both_out")));
  EXPECT_EQ(both.status, 1) << both.output;
  EXPECT_NE(both.output.find("not both"), std::string::npos) << both.output;
  const CliRun starts = RunCli(fmt::format("track {} {} --starts 0", video.string(), Common(f.dir / "starts_out")));
  EXPECT_EQ(starts.status, 1) << starts.output;
  EXPECT_NE(starts.output.find("--starts"), std::string::npos) << starts.output;
  const CliRun model = RunCli(fmt::format("track {} --model {} --tracker {} --out {}", video.string(),
                                          (f.dir / "short.avi").string(), f.tracker.string(),
                                          (f.dir / "model_out").string()));
  EXPECT_EQ(model.status, 1) << model.output;
  EXPECT_NE(model.output.find("short.avi"), std::string::npos) << model.output;
}

TEST(TrackCommand, AnInterruptFinishesTheFrameAndClosesTheFiles) {
  const Files& f = SharedFiles();
  const auto video = f.dir / "long.avi";
  WriteFacelessVideo(video, 1500);
  const auto out = f.dir / "interrupt_out";
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const std::string args = fmt::format("track {} {} --redetect-every 1", video.string(), Common(out));
    execl("/bin/sh", "sh", "-c", ("exec " + std::string(GOMBF_CLI) + " " + args + " >/dev/null 2>&1").c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until a few frames are on disk, then interrupt.
  const auto csv = out / "tracking.csv";
  for (int i = 0; i < 600 && (!std::filesystem::exists(csv) || ReadLines(csv).size() < 5); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  kill(child, SIGINT);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const auto lines = ReadLines(csv);
  ASSERT_GE(lines.size(), 5u);
  EXPECT_LT(lines.size(), 1501u);
  ExpectWellFormedCsv(csv, lines.size() - 1);
  std::ifstream summary_file(out / "summary.json");
  const auto summary = nlohmann::json::parse(summary_file);
  EXPECT_TRUE(summary["interrupted"].get<bool>());
  EXPECT_EQ(summary["frames"].get<int64_t>(), static_cast<int64_t>(lines.size() - 1));
}

}  // namespace
}  // namespace gombf
