// `gombf track` end to end on inputs that must not crash or hang it: a video without a face, an
// unreadable file, a truncated video, a camera that cannot be opened, --show without a display, an
// interrupt. Model and tracker are the procedural stand-ins (testing/procedural_faces.h), so the
// test needs no shared data and runs in seconds.
#include <fmt/ranges.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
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

#include "gombf/fitting/landmark_detector.h"
#include "gombf/io/pts.h"
#include "gombf/io/video_folder.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/model/model_file.h"
#include "testing/procedural_faces.h"
#include "gombf/regression/tracker_file.h"
#include "testing/procedural_video.h"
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
    const FaceModel model = testing::ProceduralFaceModel();
    f.model = f.dir / "face.gfm";
    f.tracker = f.dir / "t.gmbf";
    WriteFaceModel(f.model, model);
    WriteTrackerFile(f.tracker, testing::TrainTinyProceduralTracker(model, 30, 2));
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
  const CliRun run =
      RunCli(fmt::format("track {} {} --redetect-every 5 --redetect-max-interval 5", video.string(), Common(out)));
  EXPECT_EQ(run.status, 3) << run.output;
  EXPECT_NE(run.output.find("no face was tracked in any of the 30 frames"), std::string::npos) << run.output;
  ExpectWellFormedCsv(out / "tracking.csv", 30);
  const auto lines = ReadLines(out / "tracking.csv");
  for (size_t r = 1; r < lines.size(); ++r)
    EXPECT_NE(lines[r].find(",0,"), std::string::npos) << lines[r];  // success = 0
  std::ifstream summary_file(out / "summary.json");
  const auto summary = nlohmann::json::parse(summary_file);
  EXPECT_EQ(summary["frames"], 30);
  EXPECT_EQ(summary["tracked"], 0);
  EXPECT_EQ(summary["detection_attempts"], 6);  // frames 1, 6, …, 26: every 5 frames while lost (no back-off)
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
  EXPECT_EQ(starts.status, 105) << starts.output;  // refused while parsing (cli/option_ranges.h)
  EXPECT_NE(starts.output.find("--starts"), std::string::npos) << starts.output;
  // The mirrored track's settings mean nothing without it.
  const CliRun mirror =
      RunCli(fmt::format("track {} {} --mirror-starts 3", video.string(), Common(f.dir / "mirror_out")));
  EXPECT_EQ(mirror.status, 107) << mirror.output;  // CLI11's RequiresError
  EXPECT_NE(mirror.output.find("--mirror-track"), std::string::npos) << mirror.output;
  const CliRun model =
      RunCli(fmt::format("track {} --model {} --tracker {} --out {}", video.string(), (f.dir / "short.avi").string(),
                         f.tracker.string(), (f.dir / "model_out").string()));
  EXPECT_EQ(model.status, 1) << model.output;
  EXPECT_NE(model.output.find("short.avi"), std::string::npos) << model.output;
}

// A 300VW-style folder (imgs/ + annot/) of the procedural face, so `--init-from-annotations` starts
// tracking without Haar/dlib and identity.json (which records the camera) is written.
std::filesystem::path WriteProceduralVideoFolder(const std::string& name, int frames) {
  const Files& f = SharedFiles();
  const FaceModel model = ReadFaceModel(f.model);
  const auto video = testing::MakeProceduralVideo(model, LandmarkBasis(model), frames, 160, 120, 9);
  const auto folder = f.dir / name;
  std::filesystem::create_directories(folder / kFrameImagesFolder);
  std::filesystem::create_directories(folder / kAnnotationFolder);
  for (int i = 0; i < frames; ++i) {
    cv::imwrite((folder / kFrameImagesFolder / FrameFileName(i + 1, ".png")).string(), video.frames_bgr[i]);
    WritePts(folder / kAnnotationFolder / FrameFileName(i + 1, ".pts"), video.truth_landmarks[i]);
  }
  return folder;
}

nlohmann::json CameraOfRun(const std::filesystem::path& out) {
  std::ifstream in(out / "identity.json");
  return nlohmann::json::parse(in)["camera"];
}

// An OpenCV calibration file (the layout of OpenCV's calibration sample): image size, fx = fy = f,
// principal point, and the distortion coefficients when given.
std::filesystem::path WriteCalibration(const std::filesystem::path& path, int width, int height, double f, double cx,
                                       double cy, const std::vector<double>& distortion = {}) {
  std::ofstream out(path);
  out << fmt::format(
      "%YAML:1.0\n---\nimage_width: {}\nimage_height: {}\n"
      "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ {}, 0., {}, 0., {}, {}, 0., 0., 1. ]\n",
      width, height, f, cx, f, cy);
  if (!distortion.empty())
    out << fmt::format(
        "distortion_coefficients: !!opencv-matrix\n   rows: {}\n   cols: 1\n   dt: d\n"
        "   data: [ {} ]\n",
        distortion.size(), fmt::join(distortion, ", "));
  return path;
}

TEST(TrackCommand, AMirroredTrackIsNotStartedFromTheAnnotations) {
  const Files& f = SharedFiles();
  const auto folder = WriteProceduralVideoFolder("mirror_video", 2);
  const auto out = f.dir / "mirror_annotations_out";
  const CliRun run =
      RunCli(fmt::format("track {} {} --init-from-annotations --mirror-track", folder.string(), Common(out)));
  EXPECT_EQ(run.status, 1) << run.output;
  EXPECT_NE(run.output.find("--mirror-track needs the face search"), std::string::npos) << run.output;
  EXPECT_FALSE(std::filesystem::exists(out / "tracking.csv"));
}

TEST(TrackCommand, TheUsersCameraIntrinsicsAreUsedAndRecorded) {
  const Files& f = SharedFiles();
  const auto folder = WriteProceduralVideoFolder("camera_video", 4);
  const auto track = [&](const std::string& name, const std::string& camera_options) {
    const auto out = f.dir / name;
    const CliRun run =
        RunCli(fmt::format("track {} {} --init-from-annotations {}", folder.string(), Common(out), camera_options));
    EXPECT_EQ(run.status, 0) << run.output;
    return out;
  };
  const auto defaults = CameraOfRun(track("camera_default", ""));
  EXPECT_DOUBLE_EQ(defaults["focal_length_px"].get<double>(), 250.0);  // 1000 px at 640 px width, scaled
  EXPECT_DOUBLE_EQ(defaults["cx"].get<double>(), 80.0);
  EXPECT_DOUBLE_EQ(defaults["cy"].get<double>(), 60.0);

  const auto given = CameraOfRun(track("camera_given", "--focal 270 --principal-point 82.5,58"));
  EXPECT_DOUBLE_EQ(given["focal_length_px"].get<double>(), 270.0);
  EXPECT_DOUBLE_EQ(given["cx"].get<double>(), 82.5);
  EXPECT_DOUBLE_EQ(given["cy"].get<double>(), 58.0);

  // A calibration at twice the frame size is scaled to the frames.
  const auto calibration = WriteCalibration(f.dir / "calibration.yml", 320, 240, 520, 162, 118);
  const auto calibrated = CameraOfRun(track("camera_calibrated", "--calibration " + calibration.string()));
  EXPECT_DOUBLE_EQ(calibrated["focal_length_px"].get<double>(), 260.0);
  EXPECT_DOUBLE_EQ(calibrated["cx"].get<double>(), 81.0);
  EXPECT_DOUBLE_EQ(calibrated["cy"].get<double>(), 59.0);

  // A calibration with lens distortion: without --undistort a warning says so; with it the frames are
  // undistorted (summary.json names it) and tracking goes on with the same pinhole camera.
  const auto lens = WriteCalibration(f.dir / "lens.yml", 320, 240, 520, 162, 118, {-0.05, 0.01, 0, 0, 0});
  const CliRun warned = RunCli(fmt::format("track {} {} --init-from-annotations --calibration {}", folder.string(),
                                           Common(f.dir / "lens_plain"), lens.string()));
  EXPECT_EQ(warned.status, 0) << warned.output;
  EXPECT_NE(warned.output.find("not removed (add --undistort)"), std::string::npos) << warned.output;
  const auto undistorted_out = track("lens_undistorted", "--calibration " + lens.string() + " --undistort");
  EXPECT_DOUBLE_EQ(CameraOfRun(undistorted_out)["focal_length_px"].get<double>(), 260.0);
  std::ifstream summary_file(undistorted_out / "summary.json");
  const auto summary = nlohmann::json::parse(summary_file);
  EXPECT_NE(summary["input"].get<std::string>().find("undistorted with lens.yml"), std::string::npos) << summary;
  EXPECT_EQ(summary["tracked"], 4);
}

// track-vs-dlib: several trackers (a comma list and a repeated option) and dlib on the same frames,
// the trackers started from the annotations; every output file and the pooled JSON figures.
TEST(TrackCommand, TrackVsDlibComparesTrackersOnTheSameFrames) {
  const Files& f = SharedFiles();
  const auto folder = WriteProceduralVideoFolder("vs_dlib_video", 8);
  const auto out = f.dir / "vs_dlib";
  const CliRun run = RunCli(fmt::format(
      "track-vs-dlib {} --model {} --tracker {},{} --tracker {} --init-from-annotations --max-frames 6 --out {}",
      folder.string(), f.model.string(), f.tracker.string(), f.tracker.string(), f.tracker.string(), out.string()));
  ASSERT_EQ(run.status, 0) << run.output;
  std::ifstream in(out / "comparison.json");
  const nlohmann::json json = nlohmann::json::parse(in);
  EXPECT_EQ(json["frames"].get<int>(), 6);
  EXPECT_TRUE(json["init_from_annotations"].get<bool>());
  const auto& pooled = json["pooled"];
  ASSERT_EQ(pooled.size(), 4u);
  EXPECT_EQ(pooled[0]["name"], "t");
  EXPECT_EQ(pooled[1]["name"], "t-2");
  EXPECT_EQ(pooled[2]["name"], "t-3");
  EXPECT_EQ(pooled[3]["name"], "dlib");
  EXPECT_EQ(pooled[0]["error_66"]["frames"].get<int>(), 6);
  EXPECT_GE(pooled[0]["error_66"]["with_result"].get<int>(), 1);  // the first frame, from its annotation
  EXPECT_EQ(pooled[0]["error_66"], pooled[1]["error_66"]);        // the same tracker on the same frames
  EXPECT_TRUE(pooled[0].contains("lost_flag"));
  EXPECT_FALSE(pooled[3].contains("lost_flag"));
  for (const char* key : {"median", "mean", "failure_share", "auc"}) EXPECT_TRUE(pooled[0]["error_68"].contains(key));
  const auto lines = ReadLines(out / "errors.csv");
  ASSERT_EQ(lines.size(), 7u);
  EXPECT_EQ(lines[0],
            "video,frame,t_66,t_68,t_state,t_confidence,t_spread,t_appearance,t-2_66,t-2_68,t-2_state,t-2_confidence,"
            "t-2_spread,t-2_appearance,t-3_66,t-3_68,t-3_state,t-3_confidence,t-3_spread,t-3_appearance,dlib_66,"
            "dlib_68");
  EXPECT_EQ(lines[1].substr(0, lines[1].find(',')), "vs_dlib_video");
  const auto pooled_csv = ReadLines(out / "pooled.csv");
  ASSERT_EQ(pooled_csv.size(), 5u);
  EXPECT_EQ(pooled_csv[1].substr(0, 10), "t,tracker,");
  EXPECT_EQ(Fields(pooled_csv[4]), Fields(pooled_csv[0]));
  std::ifstream md(out / "comparison.md");
  const std::string report((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(report.find("Failure detection"), std::string::npos);
  EXPECT_NE(report.find("initialised from the annotations"), std::string::npos);
}

// --dlib-predictor: one more dlib column per file, named by its stem (made unique), run with the same
// Haar-box procedure: the shipped model given again must give the "dlib" column's errors exactly.
TEST(TrackCommand, TrackVsDlibAddsAColumnPerDlibPredictor) {
  if (!std::filesystem::exists(DefaultShapePredictorPath())) GTEST_SKIP() << "missing " << DefaultShapePredictorPath();
  const Files& f = SharedFiles();
  const auto folder = WriteProceduralVideoFolder("vs_dlib_predictors", 5);
  const auto out = f.dir / "vs_dlib_predictors_out";
  const std::string shipped = DefaultShapePredictorPath().string();
  const CliRun run =
      RunCli(fmt::format("track-vs-dlib {} --model {} --tracker {} --init-from-annotations "
                         "--dlib-predictor {},{} --out {}",
                         folder.string(), f.model.string(), f.tracker.string(), shipped, shipped, out.string()));
  ASSERT_EQ(run.status, 0) << run.output;
  std::ifstream in(out / "comparison.json");
  const nlohmann::json json = nlohmann::json::parse(in);
  const auto& pooled = json["pooled"];
  ASSERT_EQ(pooled.size(), 4u);
  EXPECT_EQ(pooled[1]["name"], "dlib");
  EXPECT_EQ(pooled[2]["name"], "shape_predictor_68_face_landmarks");
  EXPECT_EQ(pooled[3]["name"], "shape_predictor_68_face_landmarks-2");
  for (int m = 1; m < 4; ++m) EXPECT_EQ(pooled[m]["kind"], "dlib");
  EXPECT_EQ(pooled[2]["error_66"], pooled[1]["error_66"]);
  EXPECT_EQ(pooled[3]["error_68"], pooled[1]["error_68"]);
  ASSERT_EQ(json["dlib_predictors"].size(), 3u);
  EXPECT_EQ(json["dlib_predictors"][2]["file"], shipped);
  const auto lines = ReadLines(out / "errors.csv");
  ASSERT_EQ(lines.size(), 6u);
  EXPECT_EQ(lines[0],
            "video,frame,t_66,t_68,t_state,t_confidence,t_spread,t_appearance,dlib_66,dlib_68,"
            "shape_predictor_68_face_landmarks_66,"
            "shape_predictor_68_face_landmarks_68,shape_predictor_68_face_landmarks-2_66,"
            "shape_predictor_68_face_landmarks-2_68");
  for (size_t r = 1; r < lines.size(); ++r) {
    std::vector<std::string> fields;
    std::stringstream row(lines[r]);
    for (std::string field; std::getline(row, field, ',');) fields.push_back(field);
    // t's six columns (66, 68, state, confidence, spread, appearance) first, then dlib's and each predictor's.
    fields.resize(14);
    EXPECT_EQ(fields[10], fields[8]) << lines[r];
    EXPECT_EQ(fields[12], fields[8]) << lines[r];
  }
  EXPECT_EQ(ReadLines(out / "pooled.csv").size(), 5u);
  std::ifstream md(out / "comparison.md");
  const std::string report((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(report.find("\"shape_predictor_68_face_landmarks-2\" = " + shipped), std::string::npos) << report;
  EXPECT_NE(report.find("\"dlib\" = the shipped model"), std::string::npos) << report;

  const CliRun missing = RunCli(fmt::format("track-vs-dlib {} --model {} --tracker {} --dlib-predictor {} --out {}",
                                            folder.string(), f.model.string(), f.tracker.string(),
                                            (f.dir / "absent.dat").string(), (f.dir / "vs_dlib_absent_out").string()));
  EXPECT_EQ(missing.status, 1) << missing.output;
  EXPECT_NE(missing.output.find("--dlib-predictor " + (f.dir / "absent.dat").string() + ": file not found"),
            std::string::npos)
      << missing.output;
}

TEST(TrackCommand, CameraOptionMistakesAreNamed) {
  const Files& f = SharedFiles();
  const auto video = f.dir / "camera_short.avi";
  WriteFacelessVideo(video, 3);
  const auto expect_error = [&](const std::string& options, const std::string& named) {
    const CliRun run = RunCli(fmt::format("track {} {} {}", video.string(), Common(f.dir / "camera_bad"), options));
    EXPECT_NE(run.status, 0) << options << "\n" << run.output;  // 1, or CLI11's 105 for a value refused while parsing
    EXPECT_NE(run.output.find(named), std::string::npos) << options << "\n" << run.output;
  };
  expect_error("--focal 0", "--focal: 0 is not in [1, 100000]");
  expect_error("--focal 9x", "--focal: '9x' is not a number in [1, 100000]");
  expect_error("--principal-point 320", "--principal-point: '320' has 1 item(s), not 2");
  expect_error("--principal-point 1,2,3", "'1,2,3' has 3 item(s), not 2");
  expect_error("--principal-point 1000,60", "principal point (1000, 60) lies outside the 160x120 image");
  expect_error("--calibration " + (f.dir / "absent.yml").string(),
               "absent.yml: camera calibration file does not exist");
  expect_error("--calibration x.yml --focal 900", "leave out --focal");
  expect_error("--undistort", "--undistort needs --calibration");
  // 160x120 frames with a 4:3 calibration pass; a 16:9 one is the wrong camera.
  const auto wide = WriteCalibration(f.dir / "wide.yml", 1280, 720, 1000, 640, 360);
  expect_error("--calibration " + wide.string(), "another aspect ratio");
  expect_error("--calibration " + wide.string() + " --undistort", "has no non-zero distortion coefficients");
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
