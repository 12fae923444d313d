// Issue 13 classes 2-4 end to end: the output policy of every command (a used output folder refused,
// --overwrite clearing stale frames, outputs equal to inputs refused, a folder where a file is written),
// frame numbering by the frames' own names and `gombf eval` on predictions that do not line up, and
// SIGTERM / kill -9 against running commands (summary.json, overlay.mp4, label's .gds). Model and
// tracker are the procedural stand-ins (testing/procedural_faces.h): seconds per test.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "cli_run.h"
#include "gombf/io/pts.h"
#include "gombf/io/training_set.h"
#include "gombf/io/video_folder.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/model/model_file.h"
#include "testing/procedural_faces.h"
#include "gombf/regression/tracker_file.h"
#include "testing/procedural_video.h"
#include "test_support.h"

namespace gombf {
namespace {

namespace fs = std::filesystem;

struct Files {
  fs::path dir, model, tracker, video;  // video: a 300VW folder (imgs/ + annot/) of the procedural face
};

fs::path WriteVideoFolder(const fs::path& folder, const FaceModel& model, const std::vector<int>& numbers) {
  const auto video =
      testing::MakeProceduralVideo(model, LandmarkBasis(model), static_cast<int>(numbers.size()), 160, 120, 9);
  for (size_t i = 0; i < numbers.size(); ++i) {
    fs::create_directories(folder / kFrameImagesFolder);
    cv::imwrite((folder / kFrameImagesFolder / FrameFileName(numbers[i], ".png")).string(), video.frames_bgr[i]);
    WritePts(folder / kAnnotationFolder / FrameFileName(numbers[i], ".pts"), video.truth_landmarks[i]);
  }
  return folder;
}

const Files& SharedFiles() {
  static const Files files = [] {
    Files f;
    f.dir = testing::ScratchDir("cli_output_policy");
    const FaceModel model = testing::ProceduralFaceModel();
    f.model = f.dir / "face.gfm";
    f.tracker = f.dir / "t.gmbf";
    WriteFaceModel(f.model, model);
    WriteTrackerFile(f.tracker, testing::TrainTinyProceduralTracker(model, 30, 2));
    f.video = WriteVideoFolder(f.dir / "video", model, {1, 2, 3, 4, 5, 6, 7, 8});
    return f;
  }();
  return files;
}

std::string Track(const fs::path& input, const fs::path& out, const std::string& extra = "") {
  const Files& f = SharedFiles();
  return fmt::format("track {} --model {} --tracker {} --out {} --quiet --init-from-annotations {}", input.string(),
                     f.model.string(), f.tracker.string(), out.string(), extra);
}

std::vector<std::string> ReadLines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<int64_t> CsvFrameNumbers(const fs::path& csv) {
  std::vector<int64_t> numbers;
  const auto lines = ReadLines(csv);
  for (size_t r = 1; r < lines.size(); ++r) numbers.push_back(std::stoll(lines[r].substr(0, lines[r].find(','))));
  return numbers;
}

std::vector<int64_t> FileNumbers(const fs::path& folder, const std::string& extension) {
  std::vector<int64_t> numbers;
  for (const auto& [number, file] : ListFrameFiles(folder, extension)) numbers.push_back(number);
  return numbers;
}

bool Contains(const testing::CliResult& run, const std::string& text) {
  return run.output.find(text) != std::string::npos;
}

// No temporary file of an atomic write may stay behind a refused command.
bool HasPartialFile(const fs::path& folder) {
  if (!fs::exists(folder)) return false;
  for (const auto& entry : fs::recursive_directory_iterator(folder))
    if (entry.path().filename().string().find(".partial") != std::string::npos) return true;
  return false;
}

TEST(OutputPolicy, ASecondTrackIntoAUsedFolderIsRefusedAndOverwriteClearsStaleFrames) {
  const Files& f = SharedFiles();
  const fs::path out = f.dir / "track_twice";
  const auto first = testing::RunGombf(Track(f.video, out, "--obj-every 1"));
  ASSERT_EQ(first.status, 0) << first.output;
  ASSERT_EQ(FileNumbers(out / "landmarks", ".pts").size(), 8u);
  ASSERT_FALSE(FileNumbers(out / "meshes", ".obj").empty());

  const auto again = testing::RunGombf(Track(f.video, out, "--max-frames 3"));
  EXPECT_EQ(again.status, 1) << again.output;
  EXPECT_TRUE(Contains(again, "--out " + out.string() + ": the folder is not empty")) << again.output;
  EXPECT_TRUE(Contains(again, "give --overwrite")) << again.output;
  EXPECT_EQ(FileNumbers(out / "landmarks", ".pts").size(), 8u);  // untouched

  std::ofstream(out / "my-notes.txt") << "not gombf's";
  const auto overwrite = testing::RunGombf(Track(f.video, out, "--max-frames 3 --overwrite"));
  ASSERT_EQ(overwrite.status, 0) << overwrite.output;
  EXPECT_EQ(FileNumbers(out / "landmarks", ".pts"), (std::vector<int64_t>{1, 2, 3}));  // frames 4-8 gone
  EXPECT_FALSE(fs::exists(out / "meshes"));                                            // this run wrote none
  EXPECT_EQ(CsvFrameNumbers(out / "tracking.csv"), (std::vector<int64_t>{1, 2, 3}));
  EXPECT_TRUE(fs::exists(out / "my-notes.txt"));  // foreign files are kept
  // eval now scores this run only.
  const auto eval = testing::RunGombf("eval --gt " + f.video.string() + " --pred " + out.string());
  EXPECT_EQ(eval.status, 0) << eval.output;
  EXPECT_TRUE(Contains(eval, "3 of 8 ground-truth frames matched, 5 missing")) << eval.output;
}

TEST(OutputPolicy, FramesOfANumberedFolderKeepTheirNumbersAndEvalSaysWhatDoesNotLineUp) {
  const Files& f = SharedFiles();
  const FaceModel model = ReadFaceModel(f.model);
  // A gap: frames 3 and 4 are missing, numbering restarts at 5.
  const fs::path video = WriteVideoFolder(f.dir / "gap_video", model, {1, 2, 5, 6, 7, 10});
  const fs::path out = f.dir / "gap_out";
  const auto run = testing::RunGombf(Track(video, out));
  ASSERT_EQ(run.status, 0) << run.output;
  const std::vector<int64_t> numbers{1, 2, 5, 6, 7, 10};
  EXPECT_EQ(CsvFrameNumbers(out / "tracking.csv"), numbers);
  EXPECT_EQ(FileNumbers(out / "landmarks", ".pts"), numbers);
  const auto aligned = testing::RunGombf("eval --gt " + video.string() + " --pred " + out.string());
  EXPECT_EQ(aligned.status, 0) << aligned.output;
  EXPECT_FALSE(Contains(aligned, "do not line up")) << aligned.output;

  // Predictions numbered by position (what the old numbering wrote): the mismatch is spelled out.
  const fs::path shifted = f.dir / "gap_by_position";
  int position = 0;
  for (const auto& [number, points] : ReadFrameLandmarks(out / "landmarks"))
    WriteFramePrediction(shifted, ++position, points);
  const auto mismatch = testing::RunGombf("eval --gt " + video.string() + " --pred " + shifted.string());
  EXPECT_EQ(mismatch.status, 0) << mismatch.output;
  // Positions 1-6 against numbers 1, 2, 5, 6, 7, 10: 3 and 4 have no ground truth, 7 and 10 no prediction.
  EXPECT_TRUE(Contains(mismatch, "do not line up: 4 of 6 ground-truth frames matched, 2 missing")) << mismatch.output;
  EXPECT_TRUE(Contains(mismatch, "2 predicted frames without ground truth")) << mismatch.output;
  EXPECT_TRUE(Contains(mismatch, "missing 2 (7, 10); extra 2 (3-4)")) << mismatch.output;

  // Nothing in common: an error, and no report.
  const fs::path far = f.dir / "far_predictions";
  for (int number = 500; number < 503; ++number) WriteFramePrediction(far, number, ReadPts(video / "annot/000001.pts"));
  const auto none = testing::RunGombf("eval --gt " + video.string() + " --pred " + far.string() + " --out " +
                                      (f.dir / "far_report").string());
  EXPECT_EQ(none.status, 1) << none.output;
  EXPECT_TRUE(Contains(none, "no frame of far_predictions matches the ground truth")) << none.output;
  EXPECT_FALSE(fs::exists(f.dir / "far_report" / "report.md"));
}

// Every command with a file or folder output refuses one that is (or links to) one of its inputs,
// before any work, and leaves the input as it was.
TEST(OutputPolicy, AnOutputThatIsAnInputIsRefusedByEveryCommand) {
  const Files& f = SharedFiles();
  const fs::path d = f.dir / "same";
  fs::create_directories(d);
  const std::string m = f.model.string(), t = f.tracker.string(), v = f.video.string();
  fs::copy_file(f.video / "imgs" / "000001.png", d / "face.png");
  fs::copy_file(f.video / "annot" / "000001.pts", d / "face.pts");
  fs::create_directories(d / "imgs");
  fs::copy_file(f.video / "imgs" / "000001.png", d / "imgs" / "face.png");
  std::ofstream(d / "log.csv") << "stage\n";
  fs::create_symlink(f.model, d / "model-link.gfm");
  fs::create_hard_link(f.tracker, d / "tracker-hardlink.gmbf");
  const std::string png = (d / "face.png").string(), pts = (d / "face.pts").string();
  const auto size_of = [](const fs::path& p) { return fs::file_size(p); };
  const auto model_size = size_of(f.model), tracker_size = size_of(f.tracker);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"model import-ict " + d.string() + " -o " + d.string(), "is a folder"},
      {"label --model " + m + " --images " + d.string() + " --out " + m, "is the same file as the input"},
      {"label --model " + m + " --images " + d.string() + " --out " + (d / "model-link.gfm").string(),
       "is the same file as the input"},
      {"label --model " + m + " --images " + d.string() + " --out x.gds --overlay " + d.string(),
       "is the same folder as the input"},
      {"fit " + png + " --pts " + pts + " --model " + m + " --out " + pts, "is the same file as the input"},
      {"model render --model " + m + " --out " + m, "is the same file as the input"},
      {"synth images --model " + m + " --out " + d.string() + " --count 1 --overwrite --style transfer --source " +
           (d / "images" / "x.gds").string(),
       ""},  // (a non-existent source: refused for another reason below)
      {"synth video --model " + m + " --out " + d.string() + " --backgrounds " + d.string(), "is the same folder"},
      {"synth warp-video --faces " + d.string() + " --out " + d.string(), "is the same folder as the input"},
      {"synth warp-video --image " + (d / "imgs" / "face.png").string() + " --pts " + pts + " --out " + d.string() +
           " --overwrite",
       "--overwrite would delete"},
      {"train --model " + m + " --data " + t + " --out " + t, "is the same file as the input"},
      {"train --model " + m + " --data " + t + " --out " + (d / "new.gmbf").string() + " --log " +
           (d / "new.gmbf").string(),
       "--log"},
      {"train-plot --log " + (d / "log.csv").string() + " --out " + (d / "log.csv").string(), "is the same file"},
      {"tracker-info " + t + " --json " + (d / "tracker-hardlink.gmbf").string(), "is the same file as the input"},
      {"track-eval --track " + v + " --truth " + v + " --csv " + (f.video / "annot" / "000001.pts").string(), ""},
      {"track " + v + " --model " + m + " --tracker " + t + " --out " + v, "is the same folder as the input"},
      {"track-vs-dlib " + v + " --model " + m + " --tracker " + t + " --out " + v, "is the same folder as the input"},
      {"eval --gt " + v + " --pred " + v + " --out " + v, "is the same folder as the input"},
      {"bench predict --model " + m + " --tracker " + t + " --data " + t + " --json " + t, "is the same file"},
      {"bench startup --model " + m + " --tracker " + t + " --json " + m, "is the same file"},
      {"eval-dlib --faces " + d.string() + " --predictor " + t + " --json " + t, "is the same file"},
      {"train-dlib --faces " + d.string() + " --out " + d.string(), "is a folder"},
      {"demo --tiny --model " + m + " --out " + d.string() + " --faces " + d.string(), "is the same folder"},
      {"experiment ablations --size tiny --model " + m + " --out " + d.string() + " --faces-root " + d.string(),
       "is the same folder"},
  };
  int refused = 0;
  for (const auto& [arguments, expected] : cases) {
    if (expected.empty()) continue;
    const auto run = testing::RunGombf(arguments);
    EXPECT_NE(run.status, 0) << arguments << "\n" << run.output;
    EXPECT_TRUE(Contains(run, expected)) << arguments << "\n" << run.output;
    refused += run.status != 0;
  }
  EXPECT_EQ(refused, 22);
  EXPECT_EQ(size_of(f.model), model_size);
  EXPECT_EQ(size_of(f.tracker), tracker_size);
  EXPECT_TRUE(fs::exists(d / "face.png"));
  EXPECT_TRUE(fs::exists(d / "imgs" / "face.png"));
  EXPECT_TRUE(fs::is_regular_file(f.video / "annot" / "000001.pts"));
  // track-eval's --csv onto the track's own tracking.csv.
  const fs::path run_dir = f.dir / "same_track";
  ASSERT_EQ(testing::RunGombf(Track(f.video, run_dir, "--max-frames 2")).status, 0);
  const auto csv = testing::RunGombf("track-eval --track " + run_dir.string() + " --truth " + v + " --csv " +
                                     (run_dir / "tracking.csv").string());
  EXPECT_EQ(csv.status, 1) << csv.output;
  EXPECT_TRUE(Contains(csv, "is the same file as the input")) << csv.output;
  EXPECT_EQ(ReadLines(run_dir / "tracking.csv").size(), 3u);
}

TEST(OutputPolicy, AFolderWhereAFileIsWrittenIsOneClearMessageAndLeavesNoPartialFile) {
  const Files& f = SharedFiles();
  const fs::path d = f.dir / "folder_for_file";
  fs::create_directories(d / "taken.gds");
  const std::string m = f.model.string(), t = f.tracker.string(), taken = (d / "taken.gds").string();
  const std::vector<std::string> commands = {
      "label --model " + m + " --images " + f.video.string() + "/imgs --out " + taken,
      "model render --model " + m + " --out " + taken,
      "train --model " + m + " --data x.gds --out " + taken,
      "fit " + (f.video / "imgs/000001.png").string() + " --model " + m + " --out " + taken,
      "tracker-info " + t + " --json " + taken,
      "model import-ict " + f.dir.string() + " -o " + taken,
      "train-plot --log x.csv --out " + taken,
      "bench startup --model " + m + " --tracker " + t + " --json " + taken,
  };
  for (const std::string& command : commands) {
    const auto run = testing::RunGombf(command);
    EXPECT_EQ(run.status, 1) << command << "\n" << run.output;
    EXPECT_TRUE(Contains(run, taken + ": is a folder, but a file is written here; give a file name")) << command << "\n"
                                                                                                      << run.output;
    EXPECT_FALSE(Contains(run, "filesystem error")) << run.output;
  }
  EXPECT_FALSE(HasPartialFile(d));
  // A file where a folder is written.
  std::ofstream(d / "plain") << "x";
  const auto folder = testing::RunGombf(Track(f.video, d / "plain"));
  EXPECT_EQ(folder.status, 1) << folder.output;
  EXPECT_TRUE(Contains(folder, "is a file, but a folder is written here")) << folder.output;
}

TEST(OutputPolicy, SynthIntoAnOldFolderIsRefusedAndOverwriteLeavesNoStaleFrame) {
  const Files& f = SharedFiles();
  const fs::path out = f.dir / "synth_video";
  const std::string base = "synth warp-video --image " + (f.video / "imgs" / "000001.png").string() + " --pts " +
                           (f.video / "annot" / "000001.pts").string() +
                           " --width 160 --height 120 --eye-distance 20,30 --out " + out.string();
  ASSERT_EQ(testing::RunGombf(base + " --frames 5").status, 0);
  ASSERT_EQ(FileNumbers(out / "annot", ".pts").size(), 5u);
  const auto again = testing::RunGombf(base + " --frames 2");
  EXPECT_EQ(again.status, 1) << again.output;
  EXPECT_TRUE(Contains(again, "the folder is not empty")) << again.output;
  const auto overwrite = testing::RunGombf(base + " --frames 2 --overwrite");
  ASSERT_EQ(overwrite.status, 0) << overwrite.output;
  EXPECT_EQ(FileNumbers(out / "annot", ".pts"), (std::vector<int64_t>{1, 2}));
  EXPECT_EQ(FileNumbers(out / "imgs", ".jpg"), (std::vector<int64_t>{1, 2}));
}

// (The procedural model has no wireframe, so these runs have no --overlay; the overlay's rename after
// SIGTERM and its absence under the final name after kill -9 were checked with the ICT model: see
// docs/robustness.md.)
// Starts `arguments` as a child process (output discarded) and returns its pid.
pid_t Start(const std::string& arguments, const fs::path& log = "/dev/null") {
  const pid_t child = fork();
  if (child == 0) {
    execl("/bin/sh", "sh", "-c",
          ("exec " + std::string(GOMBF_CLI) + " " + arguments + " >" + log.string() + " 2>&1").c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return child;
}

bool WaitFor(const std::function<bool()>& condition, double seconds = 60) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

fs::path LongVideoFolder() {
  static const fs::path folder = [] {
    const Files& f = SharedFiles();
    std::vector<int> numbers(400);
    for (int i = 0; i < 400; ++i) numbers[i] = i + 1;
    return WriteVideoFolder(f.dir / "long_video", ReadFaceModel(f.model), numbers);
  }();
  return folder;
}

TEST(OutputPolicy, SigtermToTrackWritesTheSummarySayingWhatIsComplete) {
  const fs::path out = SharedFiles().dir / "sigterm";
  const pid_t child = Start(Track(LongVideoFolder(), out));
  ASSERT_GT(child, 0);
  ASSERT_TRUE(WaitFor([&] { return fs::exists(out / "tracking.csv") && ReadLines(out / "tracking.csv").size() > 5; }));
  kill(child, SIGTERM);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  std::ifstream summary_file(out / "summary.json");
  const auto summary = nlohmann::json::parse(summary_file);
  EXPECT_TRUE(summary["interrupted"].get<bool>());
  EXPECT_FALSE(summary["complete"].get<bool>());
  const int64_t frames = summary["frames"].get<int64_t>();
  EXPECT_LT(frames, 400);
  EXPECT_EQ(summary["outputs"]["tracking.csv"]["rows"].get<int64_t>(), frames);
  EXPECT_FALSE(summary["outputs"]["tracking.csv"]["complete"].get<bool>());
  EXPECT_EQ(ReadLines(out / "tracking.csv").size(), static_cast<size_t>(frames + 1));
}

TEST(OutputPolicy, AfterKill9NothingClaimsToBeCompleteAndOverwriteClearsTheDebris) {
  const fs::path out = SharedFiles().dir / "kill9";
  const pid_t child = Start(Track(LongVideoFolder(), out));
  ASSERT_GT(child, 0);
  ASSERT_TRUE(WaitFor([&] { return fs::exists(out / "tracking.csv") && ReadLines(out / "tracking.csv").size() > 5; }));
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  EXPECT_FALSE(fs::exists(out / "summary.json"));  // never written: the run did not end
  // A re-run into it is refused, and --overwrite clears the debris.
  const auto refused = testing::RunGombf(Track(SharedFiles().video, out));
  EXPECT_EQ(refused.status, 1) << refused.output;
  const auto again = testing::RunGombf(Track(SharedFiles().video, out, "--overwrite"));
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(FileNumbers(out / "landmarks", ".pts").size(), 8u);  // none of the long video's frames stay
  std::ifstream summary_file(out / "summary.json");
  EXPECT_TRUE(nlohmann::json::parse(summary_file)["complete"].get<bool>());
}

TEST(OutputPolicy, AnInterruptedLabelLeavesNoGdsUnderTheFinalName) {
  const Files& f = SharedFiles();
  const fs::path out = f.dir / "label" / "set.gds";
  fs::create_directories(out.parent_path());
  const fs::path log = f.dir / "label" / "log.txt";
  // 12,000 annotated images (each of 400 frames thirty times, hard links: no copies), labelled one at a
  // time: about 15 s on one idle core, and the first progress line comes after 2 s, so SIGTERM always
  // arrives while most are still to do (with 1,200 a fast machine finished before the first line).
  const fs::path faces = f.dir / "label" / "faces";
  fs::create_directories(faces);
  const int copies = 30, frames = 400;
  for (int copy = 0; copy < copies; ++copy)
    for (int n = 1; n <= frames; ++n) {
      const int number = copy * frames + n;
      fs::create_hard_link(LongVideoFolder() / "imgs" / FrameFileName(n, ".png"),
                           faces / FrameFileName(number, ".png"));
      fs::create_hard_link(LongVideoFolder() / "annot" / FrameFileName(n, ".pts"),
                           faces / FrameFileName(number, ".pts"));
    }
  const pid_t child = Start(
      "label --model " + f.model.string() + " --images " + faces.string() + " --out " + out.string() + " --threads 1",
      log);
  ASSERT_GT(child, 0);
  ASSERT_TRUE(WaitFor([&] {
    std::ifstream in(log);
    return std::string(std::istreambuf_iterator<char>(in), {}).find("label faces:") != std::string::npos;
  }));
  kill(child, SIGTERM);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_FALSE(fs::exists(out));
  const fs::path kept = f.dir / "label" / "set.interrupted.gds";
  ASSERT_TRUE(fs::exists(kept));
  EXPECT_FALSE(HasPartialFile(out.parent_path()));
  // The kept set holds what was labelled before the signal, and the report says so.
  const size_t labelled = ReadTrainingSet(kept).samples.size();
  EXPECT_GT(labelled, 0u);
  EXPECT_LT(labelled, static_cast<size_t>(copies * frames));
  std::ifstream in(log);
  const std::string text(std::istreambuf_iterator<char>(in), {});
  EXPECT_NE(text.find(fmt::format("wrote {} samples to {} (interrupted after {} of {} images: the set is incomplete",
                                  labelled, kept.string(), labelled, copies * frames)),
            std::string::npos)
      << text;
  EXPECT_NE(text.find(fmt::format("not attempted (interrupted): {} of {} images", copies * frames - labelled,
                                  copies * frames)),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace gombf
