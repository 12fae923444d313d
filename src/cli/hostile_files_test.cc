// Issue 13 class 6: every file a command reads, given as a directory, a named pipe, an empty file,
// /dev/null or (as an unprivileged user) a file without read permission, ends the command with one
// message naming the path, what it should have been and the real reason (core/readable_file.h), and a
// non-zero exit — never std::bad_alloc, OpenCV's "not a format it reads", a wrong "does not exist" or a
// hang on the pipe. Each run is bounded by `timeout` so a regression shows as a failure, not a stuck
// test. Model, tracker and training set are the procedural stand-ins (fast, no shared data).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <string>
#include <vector>

#include "gombf/core/binary_file.h"
#include "gombf/io/pts.h"
#include "gombf/model/model_file.h"
#include "testing/procedural_faces.h"
#include "gombf/regression/tracker_file.h"
#include "testing/procedural_video.h"
#include "cli_run.h"
#include "test_support.h"

namespace gombf {
namespace {

struct Inputs {
  std::filesystem::path dir, model, tracker, set, image, pts, calibration;
  // The hostile paths, by kind.
  std::filesystem::path folder, pipe, empty, devnull = "/dev/null";
};

const Inputs& SharedInputs() {
  static const Inputs inputs = [] {
    Inputs in;
    // Under /tmp: the unreadable-file cases run as "nobody", who must reach every other input.
    in.dir = std::filesystem::temp_directory_path() / fmt::format("gombf-hostile-files-{}", getpid());
    std::filesystem::remove_all(in.dir);
    std::filesystem::create_directories(in.dir);
    std::filesystem::permissions(in.dir, std::filesystem::perms::all);
    const FaceModel model = testing::ProceduralFaceModel();
    in.model = in.dir / "face.gfm";
    WriteFaceModel(in.model, model);
    in.tracker = in.dir / "t.gmbf";
    WriteTrackerFile(in.tracker, testing::TrainTinyProceduralTracker(model, 20, 1));
    testing::ProceduralSet set = testing::MakeProceduralSet(model, 4, 7, 128, 128, "hostile");
    in.set = testing::WriteProceduralSet(set, in.dir / "set", "set");
    in.image = set.set.samples[0].image;
    in.pts = in.dir / "face.pts";
    WriteTextFileAtomically(in.pts, FormatPts(set.set.samples[0].landmarks_px, PtsStyle::kWithHeader));
    in.calibration = in.dir / "camera.yml";
    WriteTextFileAtomically(
        in.calibration,
        "%YAML:1.0\n---\nimage_width: 128\nimage_height: 128\ncamera_matrix: !!opencv-matrix\n"
        "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 200., 0., 64., 0., 200., 64., 0., 0., 1. ]\n");
    in.folder = in.dir / "a-folder";
    in.pipe = in.dir / "a-pipe";
    in.empty = in.dir / "an-empty-file";
    std::filesystem::create_directories(in.folder);
    mkfifo(in.pipe.c_str(), 0666);
    { std::ofstream(in.empty); }
    for (const auto& entry : std::filesystem::recursive_directory_iterator(in.dir))
      std::filesystem::permissions(entry.path(), std::filesystem::perms::all, std::filesystem::perm_options::add);
    return in;
  }();
  return inputs;
}

struct FileInput {
  std::string command;           // with {} where the hostile path goes
  std::string what;              // how the message calls the file: "tracker file", "face model file", …
  bool folder_is_valid = false;  // the input may be a folder (a video input: an image folder)
};

std::vector<FileInput> FileInputs() {
  const Inputs& in = SharedInputs();
  const std::string m = in.model.string(), t = in.tracker.string(), s = in.set.string(), i = in.image.string();
  const std::string out = (in.dir / "out").string();
  const std::string frames = in.set.parent_path().string();  // the set's images: an image folder
  return {
      {"tracker-info {}", "tracker file"},
      {"tracker-convert {} --leaf-precision int8 -o " + (in.dir / "c.gmbf").string(), "tracker file"},
      {"model info {}", "face model file"},
      {"model render --model {} --out " + (in.dir / "r.png").string(), "face model file"},
      {fmt::format("fit {} --model {}", i, "{}"), "face model file"},
      {fmt::format("fit {} --model {}", "{}", m), "image"},
      {fmt::format("fit {} --model {} --pts {}", i, m, "{}"), ".pts file"},
      {fmt::format("fit {} --model {} --pts {} --calibration {}", i, m, in.pts.string(), "{}"),
       "camera calibration file"},
      {fmt::format("train --model {} --data {} --out {}/x.gmbf --stages 1", m, "{}", out), "training set"},
      {fmt::format("train --model {} --data {} --validation {} --out {}/y.gmbf --stages 1", m, s, "{}", out),
       "training set"},
      {fmt::format("train --model {} --data {} --out {}/z.gmbf --stages 1", "{}", s, out), "face model file"},
      {fmt::format("bench predict --model {} --tracker {} --data {}", m, "{}", s), "tracker file"},
      {fmt::format("bench predict --model {} --tracker {} --data {}", m, t, "{}"), "training set"},
      {fmt::format("synth images --model {} --style transfer --source {} --count 1 --out {}/syn", m, "{}", out),
       "training set"},
      {fmt::format("synth images --model {} --poses {} --count 1 --out {}/syn2", m, "{}", out), "training set"},
      {fmt::format("track {} --model {} --tracker {} --out {}/trk --quiet", frames, m, "{}", out), "tracker file"},
      {fmt::format("track {} --model {} --tracker {} --out {}/trk --quiet", frames, "{}", t, out), "face model file"},
      {fmt::format("track {} --model {} --tracker {} --out {}/trk --quiet --calibration {}", frames, m, t, out, "{}"),
       "camera calibration file"},
      {fmt::format("track {} --model {} --tracker {} --out {}/trk --quiet", "{}", m, t, out), "video", true},
  };
}

struct Kind {
  std::string name;
  std::filesystem::path path;
  std::string reason;
};

std::vector<Kind> Kinds() {
  const Inputs& in = SharedInputs();
  return {{"a directory", in.folder, "is a directory, not a file"},
          {"a named pipe", in.pipe, "is a named pipe (FIFO), not a regular file"},
          {"an empty file", in.empty, "is empty (0 bytes)"},
          {"/dev/null", in.devnull, "is a character device, not a regular file"}};
}

TEST(HostileFiles, EveryFileInputRefusesDirectoriesPipesEmptyFilesAndDevNullByName) {
  int cases = 0;
  for (const FileInput& input : FileInputs()) {
    for (const Kind& kind : Kinds()) {
      if (kind.name == "a directory" && input.folder_is_valid) continue;
      const std::string arguments = fmt::format(fmt::runtime(input.command), kind.path.string());
      const testing::CliResult run = testing::RunGombf(arguments, "timeout 60");
      const std::string expected = fmt::format("{}: {} {}", kind.path.string(), input.what, kind.reason);
      EXPECT_EQ(run.status, 1) << arguments << "\n" << run.output;
      EXPECT_NE(run.output.find(expected), std::string::npos)
          << "gombf " << arguments << "\nexpected: " << expected << "\ngot: " << run.output;
      ++cases;
    }
  }
  EXPECT_GT(cases, 60);
}

// As root every file is readable: these cases run the command as the unprivileged user "nobody"
// (setpriv), skipped when that is not possible.
TEST(HostileFiles, AFileWithoutReadPermissionIsNamedAsSuch) {
  const Inputs& in = SharedInputs();
  if (geteuid() != 0 || system("setpriv --reuid=65534 --regid=65534 --clear-groups true") != 0)
    GTEST_SKIP() << "needs root and setpriv to run as uid 65534";
  const auto locked = in.dir / "locked-file";
  { std::ofstream(locked) << "not readable by anyone but root"; }
  std::filesystem::permissions(locked, std::filesystem::perms::owner_write);
  int cases = 0;
  for (const FileInput& input : FileInputs()) {
    const std::string arguments = fmt::format(fmt::runtime(input.command), locked.string());
    const testing::CliResult run =
        testing::RunGombf(arguments, "HOME=/tmp timeout 60 setpriv --reuid=65534 --regid=65534 --clear-groups");
    const std::string expected = fmt::format("{}: {} cannot be read: permission denied", locked.string(), input.what);
    EXPECT_EQ(run.status, 1) << arguments << "\n" << run.output;
    EXPECT_NE(run.output.find(expected), std::string::npos)
        << "gombf " << arguments << "\nexpected: " << expected << "\ngot: " << run.output;
    ++cases;
  }
  EXPECT_GT(cases, 15);
}

}  // namespace
}  // namespace gombf
