// Every numeric option of every command is range-checked while the command line is parsed (cli/option_ranges.h):
// an out-of-range, non-finite or malformed value ends at once with a non-zero exit and one message naming the
// option, the value and the range, and nothing is written. Boundary values that are valid pass the parse (the
// command then fails on its missing input file, which proves the parse accepted them).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.h"

namespace gombf {
namespace {

namespace fs = std::filesystem;

struct Case {
  std::string command;  // the subcommand and its required arguments (OUT is replaced by a temporary folder)
  std::string option;   // e.g. "--threads"
  std::string value;    // e.g. "100000"
};

const std::string kModel = "--model /nonexistent/gombf/model.gfm";
const std::string kTracker = "--tracker /nonexistent/gombf/tracker.gmbf";

std::string Train() { return "train " + kModel + " --data /nonexistent/gombf/d.gds --out OUT/t.gmbf"; }
std::string Label() { return "label " + kModel + " --images /nonexistent/gombf/images --out OUT/l.gds"; }
std::string Fit() { return "fit /nonexistent/gombf/face.jpg " + kModel; }
std::string SynthImages() { return "synth images " + kModel + " --out OUT/si"; }
std::string SynthVideo() { return "synth video " + kModel + " --out OUT/sv"; }
std::string WarpVideo() { return "synth warp-video --faces /nonexistent/gombf/faces -o OUT/wv"; }
std::string Track() { return "track /nonexistent/gombf/v.avi " + kModel + " " + kTracker + " --out OUT/tr"; }
std::string TrackVsDlib() { return "track-vs-dlib /nonexistent/gombf/v " + kModel + " " + kTracker + " --out OUT/vs"; }
std::string Eval() { return "eval --pred /nonexistent/gombf/p --gt /nonexistent/gombf/g --out OUT/ev"; }
std::string ImportIct() { return "model import-ict /nonexistent/gombf/ict -o OUT/m.gfm"; }
std::string Render() { return "model render " + kModel + " --out OUT/r.png"; }
std::string BenchStage() { return "bench stage"; }
std::string BenchDetect() { return "bench detect --faces /nonexistent/gombf/faces --aflw ''"; }
std::string BenchPredict() { return "bench predict " + kModel + " " + kTracker + " --data /nonexistent/gombf/d.gds"; }
std::string Demo() { return "demo " + kModel + " --out OUT/demo"; }
std::string Experiment() { return "experiment gombf-vs-esr " + kModel + " --out OUT/exp"; }

// Out-of-range, non-finite and malformed values, per command and option.
const std::vector<Case>& BadValues() {
  static const std::vector<Case> cases = {
      // train
      {Train(), "--threads", "100000"},
      {Train(), "--threads", "-1"},
      {Train(), "--photometric-share", "1.5"},
      {Train(), "--photometric-jpeg", "0"},
      {Train(), "--photometric-noise", "-1"},
      {Train(), "--threads", "1.5"},
      {Train(), "--stages", "0"},
      {Train(), "--ferns", "0"},
      {Train(), "--ferns", "-5"},
      {Train(), "--depth", "13"},
      {Train(), "--features", "1"},
      {Train(), "--lambda", "0"},
      {Train(), "--lambda", "nan"},
      {Train(), "--lambda", "1,-3"},
      {Train(), "--shrinkage", "-1"},
      {Train(), "--starts", "30,8"},
      {Train(), "--starts", "30,-1,8"},
      {Train(), "--rotation-sigma", "inf"},
      {Train(), "--translation-sigma", "-1"},
      {Train(), "--depth-sigma", "1"},
      {Train(), "--expression-start-pose", "3"},
      {Train(), "--scale-copies", "17"},
      {Train(), "--train-eye-px", "40"},
      {Train(), "--train-eye-px", "4,100"},
      {Train(), "--feature-radius", "nan"},
      {Train(), "--seed", "-1"},
      {Train(), "--max-images", "-1"},
      // label (and the fit and camera options it shares with fit and track)
      {Label(), "--threads", "100000"},
      {Label(), "--limit", "-1"},
      {Label(), "--sheet", "0"},
      {Label(), "--seed", "-1"},
      {Label(), "--every", "0"},
      {Label(), "--iterations", "0"},
      {Label(), "--w1", "-1"},
      {Label(), "--w2", "nan"},
      {Label(), "--reference-eye-px", "-1"},
      {Label(), "--points", "67"},
      {Label(), "--identities", "-2"},
      {Label(), "--solver-tolerance", "0"},
      {Label(), "--scale-factor", "1"},
      {Label(), "--neighbours", "-1"},
      {Label(), "--min-face", "4"},
      {Label(), "--focal", "0"},
      {Label(), "--focal", "nan"},
      {Label(), "--focal", "1e9"},
      {Label(), "--principal-point", "320"},
      {Label(), "--principal-point", "-5,240"},
      {Label(), "--principal-point", "nan,1"},
      // fit
      {Fit(), "--focal", "-1"},
      {Fit(), "--principal-point", "1e9,2"},
      {Fit(), "--iterations", "101"},
      // synth images
      {SynthImages(), "--count", "0"},
      {SynthImages(), "--count", "-3"},
      {SynthImages(), "--size", "0"},
      {SynthImages(), "--threads", "100000"},
      {SynthImages(), "--supersampling", "5"},
      {SynthImages(), "--seed", "-1"},
      // synth video
      {SynthVideo(), "--threads", "100000"},
      {SynthVideo(), "--frames", "0"},
      {SynthVideo(), "--fps", "0"},
      {SynthVideo(), "--fps", "nan"},
      {SynthVideo(), "--size", "0x0"},
      {SynthVideo(), "--size", "640"},
      {SynthVideo(), "--size", "640x-480"},
      {SynthVideo(), "--seed", "-1"},
      {SynthVideo(), "--identity-seed", "x"},
      // synth warp-video
      {WarpVideo(), "--count", "-1"},
      {WarpVideo(), "--frames", "0"},
      {WarpVideo(), "--width", "0"},
      {WarpVideo(), "--height", "-1"},
      {WarpVideo(), "--eye-distance", "-5"},
      {WarpVideo(), "--eye-distance", "1,2,3"},
      {WarpVideo(), "--face-share", "0"},
      {WarpVideo(), "--mean-motion", "2"},
      {WarpVideo(), "--max-translation", "1"},
      {WarpVideo(), "--max-rotation-deg", "-1"},
      {WarpVideo(), "--max-scale-change", "5"},
      {WarpVideo(), "--max-brightness-change", "1"},
      {WarpVideo(), "--min-period", "1"},
      {WarpVideo(), "--noise-sigma", "100"},
      {WarpVideo(), "--pts-origin", "nan"},
      {WarpVideo(), "--jpeg-quality", "0"},
      {WarpVideo(), "--photo-extent", "20"},
      {WarpVideo(), "--seed", "-1"},
      // track
      {Track(), "--threads", "100000"},
      {Track(), "--starts", "0"},
      {Track(), "--threshold", "2"},
      {Track(), "--threshold", "nan"},
      {Track(), "--redetect-every", "0"},
      {Track(), "--redetect-max-interval", "0"},
      {Track(), "--velocity-damping", "-0.5"},
      {Track(), "--verify-every", "-1"},
      {Track(), "--verify-misses", "0"},
      {Track(), "--opencv-threads", "-2"},
      {Track(), "--outlier-start-distance", "0"},
      {Track(), "--verify-threshold", "5"},
      {Track(), "--spread-bad", "2"},
      {Track(), "--spread-good", "-0.1"},
      {Track(), "--appearance-good", "1.5"},
      {Track(), "--appearance-bad", "nan"},
      {Track(), "--coarse-scale", "0.1"},
      {Track(), "--coarse-verify-threshold", "3"},
      {Track(), "--hog-threshold", "2.5"},
      {Track(), "--hog-min-face", "20"},
      {Track(), "--hog-min-face", "500"},
      {Track(), "--haar-contrast", "gamma"},
      {Track(), "--verify-size-ratio", "1"},
      {Track(), "--verify-centre-fraction", "0"},
      {Track(), "--camera", "-1"},
      {Track(), "--camera-size", "0x0"},
      {Track(), "--obj-every", "-1"},
      {Track(), "--max-frames", "0"},
      {Track(), "--identity-frames", "0"},
      {Track(), "--mirror-starts", "-1"},
      {Track(), "--mirror-max-disagreement", "0"},
      {Track(), "--focal", "0"},
      {Track(), "--principal-point", "1,2,3"},
      // track-vs-dlib
      {TrackVsDlib(), "--max-frames", "0"},
      {TrackVsDlib(), "--off-threshold", "0"},
      {TrackVsDlib(), "--off-face-threshold", "inf"},
      {TrackVsDlib(), "--threads", "100000"},
      {TrackVsDlib(), "--opencv-threads", "-1"},
      {TrackVsDlib(), "--starts", "-1"},
      // eval
      {Eval(), "--threshold", "0"},
      {Eval(), "--threshold", "nan"},
      // model import-ict, model render
      {ImportIct(), "--identities", "101"},
      {ImportIct(), "--threads", "100000"},
      {Render(), "--width", "0"},
      {Render(), "--height", "100000"},
      {Render(), "--supersampling", "0"},
      {Render(), "--yaw", "400"},
      {Render(), "--focal", "0"},
      {Render(), "--distance", "0"},
      {Render(), "--translation", "1,2"},
      {Render(), "--translation", "nan,0,50"},
      // bench stage, detect, predict
      {BenchStage(), "--samples", "0"},
      {BenchStage(), "--esr-threads", "-1"},
      {BenchStage(), "--test-samples", "-1"},
      {BenchStage(), "--features", "1"},
      {BenchStage(), "--expressions", "-1"},
      {BenchStage(), "--depth", "0"},
      {BenchStage(), "--ferns", "0"},
      {BenchStage(), "--ferns-per-modality", "0"},
      {BenchStage(), "--shrinkage", "-1"},
      {BenchStage(), "--ridge-lambda", "0"},
      {BenchStage(), "--lambda-candidates", "1,0"},
      {BenchStage(), "--repeats", "0"},
      {BenchStage(), "--predict-rounds", "0"},
      {BenchStage(), "--threads", "100000"},
      {BenchDetect(), "--angles", "1000"},
      {BenchDetect(), "--limit", "0"},
      {BenchDetect(), "--timing-faces", "-1"},
      {BenchDetect(), "--threads", "0"},
      {BenchDetect(), "--timing-opencv-threads", "0"},
      {BenchDetect(), "--correct-below", "0"},
      {BenchPredict(), "--starts", "0"},
      {BenchPredict(), "--threads", "0,1"},
      {BenchPredict(), "--threads", "1,100000"},
      {BenchPredict(), "--images", "-1"},
      {BenchPredict(), "--rounds", "0"},
      {BenchPredict(), "--rotation-sigma", "-1"},
      {BenchPredict(), "--translation-sigma", "nan"},
      {BenchPredict(), "--seed", "-1"},
      // demo, experiment
      {Demo(), "--threads", "100000"},
      {Demo(), "--phong", "-1"},
      {Demo(), "--ibl", "-1"},
      {Demo(), "--stages", "0"},
      {Demo(), "--ferns", "0"},
      {Demo(), "--features", "0"},
      {Demo(), "--frames", "0"},
      {Demo(), "--max-faces", "-1"},
      {Experiment(), "--threads", "100000"},
      {Experiment(), "--train-images", "0"},
      {Experiment(), "--stages", "0"},
      {Experiment(), "--ferns", "0"},
      {Experiment(), "--features", "0"},
  };
  return cases;
}

std::string WithOut(std::string command, const fs::path& out) {
  for (size_t at = command.find("OUT"); at != std::string::npos; at = command.find("OUT", at))
    command.replace(at, 3, out.string());
  return command;
}

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("gombf_option_ranges_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(OptionRanges, EveryBadNumericValueFailsAtParseTimeNamingOptionValueAndRange) {
  const fs::path out = FreshDir("bad");
  const auto start = std::chrono::steady_clock::now();
  // The process start (~0.25 s of loading OpenCV, dlib, ffmpeg) dominates, so the runs go four at a time.
  const std::vector<Case>& cases = BadValues();
  std::vector<testing::CliResult> runs(cases.size());
  std::vector<double> run_seconds(cases.size());
  std::atomic<size_t> next{0};
  std::vector<std::thread> workers;
  for (int w = 0; w < 4; ++w)
    workers.emplace_back([&] {
      for (size_t i; (i = next++) < cases.size();) {
        const auto run_start = std::chrono::steady_clock::now();
        runs[i] = testing::RunGombf(WithOut(cases[i].command, out) + " " + cases[i].option + "=" + cases[i].value);
        run_seconds[i] = std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count();
      }
    });
  for (auto& worker : workers) worker.join();
  for (size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const std::string arguments = WithOut(c.command, out) + " " + c.option + "=" + c.value;
    const testing::CliResult& run = runs[i];
    const double seconds = run_seconds[i];
    EXPECT_NE(run.status, 0) << arguments << "\n" << run.output;
    // "--threads: 100000 is not in [0, 256]": the option, the value, and a range or the expected form.
    EXPECT_NE(run.output.find(c.option + ": "), std::string::npos) << arguments << "\n" << run.output;
    EXPECT_NE(run.output.find(c.value), std::string::npos) << arguments << "\n" << run.output;
    EXPECT_TRUE(run.output.find(" in [") != std::string::npos || run.output.find(" in (") != std::string::npos ||
                run.output.find(" or [") != std::string::npos || run.output.find("item(s), not") != std::string::npos ||
                run.output.find("one of {") != std::string::npos ||
                run.output.find("WIDTHxHEIGHT") != std::string::npos)
        << arguments << "\n"
        << run.output;
    EXPECT_EQ(run.output.find("does not exist"), std::string::npos) << "work started: " << arguments << "\n"
                                                                    << run.output;
    EXPECT_LT(seconds, 5.0) << arguments;
  }
  EXPECT_TRUE(fs::is_empty(out)) << "a rejected command wrote into " << out;
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // The total is printed, not asserted: each run is a process start (~0.25 s CPU of loading OpenCV, dlib,
  // ffmpeg), ~20 s for the table on 2 idle cores, ~60 s when they are shared with builds.
  std::printf("%zu out-of-range values refused in %.1f s\n", BadValues().size(), total);
  fs::remove_all(out);
}

// Valid boundary values, including the documented special ones (0: all cores, -1: all frames), pass the parse:
// the command goes on to fail on its missing input file, not on the option.
TEST(OptionRanges, BoundaryValuesThatAreValidPassTheParse) {
  const fs::path out = FreshDir("good");
  const std::vector<Case> cases = {
      {Train(), "--threads", "0"},
      {Train(), "--threads", "256"},
      {Train(), "--lambda", "1,3,10,30"},
      {Train(), "--starts", "30,0,8"},
      {Train(), "--seed", "18446744073709551615"},
      {Label(), "--identities", "-1"},
      {Label(), "--points", "68"},
      {Label(), "--focal", "1000"},
      {Label(), "--principal-point", "320,240"},
      {SynthVideo(), "--size", "640x480"},
      {SynthVideo(), "--threads", "256"},
      {Track(), "--max-frames", "-1"},
      {Track(), "--threshold", "0"},
      {Track(), "--verify-threshold", "-2"},
      {Track(), "--appearance-bad", "-1"},
      {Track(), "--coarse-scale", "1"},
      {Track(), "--hog-threshold", "-0.3"},
      {Track(), "--hog-min-face", "110"},
      {Track(), "--haar-contrast", "equalize"},
      {Track(), "--haar-contrast", "none"},
      {TrackVsDlib(), "--max-frames", "-1"},
      {WarpVideo(), "--eye-distance", "0"},
      {WarpVideo(), "--eye-distance", "55,85"},
      {Render(), "--yaw", "-180"},
  };
  for (const Case& c : cases) {
    const std::string arguments = WithOut(c.command, out) + " " + c.option + "=" + c.value;
    const testing::CliResult run = testing::RunGombf(arguments);
    EXPECT_NE(run.status, 0) << arguments << "\n" << run.output;  // the input is missing
    EXPECT_EQ(run.output.find(c.option + ": "), std::string::npos) << arguments << "\n" << run.output;
    EXPECT_EQ(run.output.find("Run with --help"), std::string::npos) << arguments << "\n" << run.output;
  }
  fs::remove_all(out);
}

}  // namespace
}  // namespace gombf
