// `gombf bench startup`: the time from nothing to "ready to track" as `gombf track` spends it, per part:
// the face model, its landmark sub-basis, the tracker file, the tracker's model check (fingerprint), the
// Eq. 10 fitter, dlib's shape predictor, the face search (Haar cascade, dlib's HOG detector) and the
// FaceTracker itself. Each part is timed alone (one after the other); the total is timed as `track`
// loads (tracking/tracking_resources.h: independent parts on their own threads). Medians over --runs
// fresh loads (the files stay in the page cache after the first: this is the warm start),
// each in a fresh process.
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <memory>
#include <thread>
#include <vector>

#include "cli/command_registry.h"
#include "cli/output_options.h"
#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/simd_level.h"
#include "gombf/core/stopwatch.h"
#include "gombf/fitting/initializer.h"
#include "gombf/tracking/tracker.h"
#include "gombf/tracking/tracking_resources.h"

namespace gombf::cli {

namespace {

struct StartupBenchArgs {
  std::string model, tracker, json;
  int runs = 5;
};

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values.empty() ? 0 : values[values.size() / 2];
}

// The face search and the tracker on top of loaded resources, as `track` makes them.
void MakeTracker(const TrackingResources& resources, double& search_ms, double& tracker_ms) {
  Stopwatch clock;
  auto search = std::make_shared<FaceInitializer>(*resources.fitter, *resources.landmark_detector, FaceSearchOptions{});
  search_ms = clock.WallMilliseconds();
  clock.Restart();
  FaceTracker tracker(
      resources.model, resources.basis, resources.trained,
      HintedFrameInitializer([search](const cv::Mat&, const cv::Mat&, const PinholeCamera&, const Eigen::VectorXd*,
                                      int64_t, const FaceSearchHint*) { return std::optional<Initialization>(); }),
      TrackerOptions{}, resources.fitter.get());
  tracker_ms = clock.WallMilliseconds();
}

void RunStartupBench(const StartupBenchArgs& args) {
  if (!args.json.empty()) CheckOutputFile(args.json, "--json", {args.model, args.tracker});
  GOMBF_CHECK(args.runs >= 1, "bench startup: --runs {} must be at least 1", args.runs);
  struct Part {
    const char* name;
    std::vector<double> ms;
  };
  std::vector<Part> parts = {{"model", {}},        {"basis", {}},       {"tracker", {}},
                             {"model_check", {}},  {"fitter", {}},      {"dlib_predictor", {}},
                             {"hog_detector", {}}, {"face_search", {}}, {"face_tracker", {}}};
  // Every load runs in a fresh child process (fork), so what a process does once (dlib's HOG detector is
  // decoded once per process) is paid by every run, as by every `gombf track`.
  constexpr size_t kValues = 10;  // the parts and the total
  auto load_in_child = [&](bool in_parallel) {
    std::array<double, kValues> values{};
    int fds[2];
    GOMBF_CHECK(::pipe(fds) == 0, "bench startup: pipe failed");
    const pid_t child = ::fork();
    GOMBF_CHECK(child >= 0, "bench startup: fork failed");
    if (child == 0) {
      ::close(fds[0]);
      int status = 0;
      try {
        const Stopwatch clock;
        const TrackingResources resources(args.model, args.tracker, {.parallel = in_parallel});
        double search_ms = 0, tracker_ms = 0;
        MakeTracker(resources, search_ms, tracker_ms);
        const StartupTimes& t = resources.times;
        values = {
            t.model_ms,        t.basis_ms, t.tracker_ms, t.model_check_ms,        t.fitter_ms, t.landmark_detector_ms,
            t.hog_detector_ms, search_ms,  tracker_ms,   clock.WallMilliseconds()};
      } catch (const std::exception& e) {
        fmt::print(stderr, "{}\n", e.what());
        status = 1;
      }
      const ssize_t written = ::write(fds[1], values.data(), sizeof(values));
      ::_exit(status != 0 || written != static_cast<ssize_t>(sizeof(values)) ? 1 : 0);
    }
    ::close(fds[1]);
    const ssize_t got = ::read(fds[0], values.data(), sizeof(values));
    ::close(fds[0]);
    int status = 0;
    ::waitpid(child, &status, 0);
    GOMBF_CHECK(got == static_cast<ssize_t>(sizeof(values)) && WIFEXITED(status) && WEXITSTATUS(status) == 0,
                "bench startup: the loading process failed");
    return values;
  };
  std::vector<double> sequential, parallel;
  for (int run = 0; run < args.runs; ++run) {
    const auto values = load_in_child(false);
    for (size_t p = 0; p < parts.size(); ++p) parts[p].ms.push_back(values[p]);
    sequential.push_back(values[kValues - 1]);
    parallel.push_back(load_in_child(true)[kValues - 1]);
  }
  const std::string simd(SimdLevelName(HostSimdLevel()));
  fmt::print("start-up to ready-to-track, median of {} runs (warm page cache), SIMD {}, {} hardware threads\n",
             args.runs, simd, std::thread::hardware_concurrency());
  nlohmann::json report;
  report["simd"] = simd;
  report["runs"] = args.runs;
  report["model"] = args.model;
  report["tracker"] = args.tracker;
  for (const Part& part : parts) {
    fmt::print("  {:<16} {:8.1f} ms\n", part.name, Median(part.ms));
    report["parts_ms"][part.name] = Median(part.ms);
  }
  fmt::print("  {:<16} {:8.1f} ms  (the parts one after the other)\n", "sequential", Median(sequential));
  fmt::print("  {:<16} {:8.1f} ms  (as `gombf track` loads: independent parts in parallel)\n", "total",
             Median(parallel));
  report["sequential_ms"] = Median(sequential);
  report["total_ms"] = Median(parallel);
  if (!args.json.empty()) {
    WriteTextFileAtomically(args.json, report.dump(2) + "\n");
    fmt::print("wrote {}\n", args.json);
  }
}

const CommandRegistration registration(93, [](CLI::App& app) {
  CLI::App* group = GroupCommand(app, "bench", "Benchmarks at the paper's scale");
  auto args = std::make_shared<StartupBenchArgs>();
  CLI::App* startup = group->add_subcommand(
      "startup",
      "Start-up of `gombf track`: ms per part (model, tracker, dlib predictor, face search, …) and in total");
  startup->add_option("--model", args->model, "Face model (.gfm)")->required();
  startup->add_option("--tracker", args->tracker, "Trained tracker (.gmbf)")->required();
  startup->add_option("--runs", args->runs, "Fresh loads; medians are reported")->capture_default_str();
  startup->add_option("--json", args->json, "Also write the figures as JSON");
  startup->callback([args] { RunStartupBench(*args); });
});

}  // namespace

}  // namespace gombf::cli
