// `gombf bench detect`: face detection for (re-)initialization, the paper's upright Haar + dlib against
// the face search (fitting/face_search.h) and its variants:
//   * rates and landmark errors on annotated crops turned in-plane by each --angles value (image and
//     .pts turned about the image centre),
//   * the same on AFLW2000-3D samples (--aflw, pt3d_68 as the truth),
//   * the time per detection on 640×480 frames holding one face at 55–85 px outer-eye distance:
//     full-frame upright, with a hint (the face's own landmarks moved by 0.1 eye distances and turned
//     by 5°, as a last tracked frame would be), and with the rotated fallbacks (the frame turned 30°).
// A face counts as found when a face is returned, and as correct when its 66-point error is below 0.1.
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "cli/command_registry.h"
#include "cli/output_options.h"
#include "cli/option_ranges.h"
#include "cli/list_options.h"
#include "gombf/core/binary_file.h"
#include "gombf/core/cpu_time.h"
#include "gombf/core/error.h"
#include "gombf/core/random.h"
#include "gombf/core/simd_level.h"
#include "gombf/core/stopwatch.h"
#include "gombf/fitting/detail/test_faces.h"
#include "gombf/fitting/face_search.h"
#include "gombf/io/aflw_mat.h"
#include "gombf/io/face_folder.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"

namespace gombf::cli {

namespace {

namespace fs = std::filesystem;

struct DetectBenchArgs {
  std::string faces;  // required
  std::string aflw;   // optional
  std::string angles = "0,10,-10,20,-20,30,-30,40,-40";
  std::string methods = "haar,search";
  int limit = 100;        // faces per folder
  int timing_faces = 40;  // 640×480 frames for the timing
  int threads = 2;        // for the rates (the timing: timing_opencv_threads)
  // OpenCV's threads for the timing: 1 (thread CPU time of the one core); more: wall time, as a search on
  // an otherwise idle machine with `gombf track`'s default (OpenCV on every core) takes it.
  int timing_opencv_threads = 1;
  double correct_below = 0.1;
  std::string json;
};

// "haar" = the paper's upright pass only; "search" = the defaults; "+hog", "+profile" add detectors,
// "+norefine" turns the roll refinement off, "+noangles" the rotated fallbacks, "+noverify" the HOG
// verification, "+verifyT" sets its threshold to T, "+vsizeR" / "+vcentreC" its size and centre tolerances, "+cverifyT"
// the coarse pass's threshold (FaceSearchOptions::verify_size_ratio, verify_centre_fraction), "+coarse" / "+coarseS" /
// "+nocoarse" the coarse pass (scale 0.5, S, none), "+equalize" / "+clahe" / "+rawgrey" the Haar passes' contrast.
FaceSearchOptions MethodOptions(const std::string& method) {
  if (method == "haar") return FaceSearchOptions::UprightOnly();
  GOMBF_CHECK(method.rfind("search", 0) == 0,
              "bench detect: unknown method '{}' (haar, search[+hog][+profile]"
              "[+norefine][+noangles])",
              method);
  FaceSearchOptions o;
  for (size_t at = method.find('+'); at != std::string::npos;) {
    const size_t next = method.find('+', at + 1);
    const std::string part = method.substr(at + 1, next == std::string::npos ? std::string::npos : next - at - 1);
    if (part == "hog")
      o.hog = true;
    else if (part == "profile")
      o.profile = true;
    else if (part == "norefine")
      o.refine_roll_deg = 0;
    else if (part == "noangles")
      o.fallback_angles_deg.clear();
    else if (part == "noverify")
      o.verify = false;
    else if (part == "nocoarse")
      o.coarse_scale = 1;
    else if (part == "coarse")
      o.coarse_scale = 0.5;
    else if (part.rfind("coarse", 0) == 0 && part.size() > 6)
      o.coarse_scale = std::stod(part.substr(6));
    else if (part == "nohog")
      o.hog = false;
    else if (part == "equalize" || part == "clahe")
      o.detector.contrast = ValueNamed(kHaarContrastNames, part, "Haar contrast");
    else if (part == "rawgrey")  // "+none" would read as no search at all
      o.detector.contrast = HaarContrast::kNone;
    else if (part.rfind("hogmin", 0) == 0 && part.size() > 6)
      o.hog = true, o.hog_min_face_px = std::stod(part.substr(6));
    else if (part.rfind("cverify", 0) == 0 && part.size() > 7)
      o.coarse_verify_threshold = std::stod(part.substr(7));
    else if (part.rfind("vsize", 0) == 0 && part.size() > 5)
      o.verify_size_ratio = std::stod(part.substr(5));
    else if (part.rfind("vcentre", 0) == 0 && part.size() > 7)
      o.verify_centre_fraction = std::stod(part.substr(7));
    else if (part.rfind("verify", 0) == 0 && part.size() > 6)
      o.verify_threshold = std::stod(part.substr(6));
    else
      Fail("bench detect: unknown method part '+{}' in '{}'", part, method);
    at = next;
  }
  return o;
}

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<size_t>(fraction * (values.size() - 1) + 0.5))];
}
double Mean(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return values.empty() ? 0 : sum / values.size();
}

struct Outcome {
  bool found = false;
  double error = 0;
  double ms = 0;
};

struct Tally {
  int images = 0, found = 0, correct = 0;
  std::vector<double> errors, ms;
  void Add(const Outcome& o, double correct_below) {
    ++images;
    ms.push_back(o.ms);
    if (!o.found) return;
    ++found;
    errors.push_back(o.error);
    if (o.error < correct_below) ++correct;
  }
  nlohmann::json Json() const {
    return {{"images", images},
            {"found", found},
            {"correct", correct},
            {"error_mean", Mean(errors)},
            {"error_median", Percentile(errors, 0.5)},
            {"ms_median", Percentile(ms, 0.5)},
            {"ms_mean", Mean(ms)}};
  }
  std::string Line() const {
    return fmt::format("found {:5.1f}%  correct {:5.1f}%  error mean {:.4f} median {:.4f}  {:6.1f} ms",
                       100.0 * found / images, 100.0 * correct / images, Mean(errors), Percentile(errors, 0.5),
                       Percentile(ms, 0.5));
  }
};

// `wall`: the search's wall time (OpenCV's workers counted), else the calling thread's CPU time.
Outcome Run(FaceSearch& search, const cv::Mat& image, const Landmarks2D& truth, const FaceSearchHint* hint = nullptr,
            bool wall = false) {
  const Stopwatch clock(CpuClock::kThread);
  const std::optional<FoundFace> face = search.Find(image, hint);
  Outcome o;
  o.ms = wall ? clock.WallMilliseconds() : 1e3 * clock.CpuSeconds();
  if (face) {
    o.found = true;
    o.error = NormalizedLandmarkError(face->landmarks_px, truth);
  }
  return o;
}

struct Face {
  cv::Mat image;
  Landmarks2D truth;
};

void RunDetectBench(const DetectBenchArgs& args) {
  if (!args.json.empty()) CheckOutputFile(args.json, "--json", InputPaths({{args.faces, args.aflw}}));
  const std::vector<std::string> methods = SplitCommaList(args.methods);
  GOMBF_CHECK(!methods.empty(), "bench detect: --methods is empty");
  for (const auto& m : methods) MethodOptions(m).Validate();
  std::vector<double> angles;
  for (const std::string& item : SplitCommaList(args.angles)) {
    char* end = nullptr;
    angles.push_back(std::strtod(item.c_str(), &end));
    GOMBF_CHECK(end && *end == 0 && std::isfinite(angles.back()), "bench detect: --angles: '{}' is not a number", item);
  }
  GOMBF_CHECK(args.limit >= 1 && args.threads >= 1 && args.timing_faces >= 0,
              "bench detect: --limit and --threads "
              "must be ≥ 1, --timing-faces ≥ 0");
  const LandmarkDetector landmarks;
  const int threads = args.threads;
  // One searcher per thread and method.
  std::vector<std::map<std::string, std::unique_ptr<FaceSearch>>> searchers(threads);
  for (auto& per_thread : searchers)
    for (const auto& m : methods) per_thread[m] = std::make_unique<FaceSearch>(landmarks, MethodOptions(m));
  nlohmann::json report;
  report["simd"] = std::string(SimdLevelName(HostSimdLevel()));
  report["correct_below"] = args.correct_below;
  fmt::print("gombf bench detect (SIMD level {}; error = 66-point mean / outer-eye distance; correct = error < {})\n",
             SimdLevelName(HostSimdLevel()), args.correct_below);

  // (i) turned crops
  std::vector<Face> all;
  for (const std::string& folder : SplitCommaList(args.faces)) {
    const FaceFolderListing listing = ListFaceFolder(folder);
    std::vector<AnnotatedFace> faces = LoadFaceAnnotations(listing);
    // Every k-th face, so a limit still samples the whole folder.
    const size_t step = std::max<size_t>(1, faces.size() / static_cast<size_t>(args.limit));
    std::vector<Face> chosen;
    for (size_t i = 0; i < faces.size() && chosen.size() < static_cast<size_t>(args.limit); i += step)
      chosen.push_back({ReadImage(faces[i].image), faces[i].landmarks_px});
    fmt::print("\n{}: {} faces\n", folder, chosen.size());
    for (double angle : angles) {
      std::map<std::string, Tally> tallies;
      std::vector<std::map<std::string, Outcome>> outcomes(chosen.size());
#pragma omp parallel for num_threads(threads) schedule(dynamic)
      for (size_t i = 0; i < chosen.size(); ++i) {
        const detail::AnnotatedImage turned = detail::RotateAnnotated(chosen[i].image, chosen[i].truth, angle);
        for (const auto& m : methods)
          outcomes[i][m] = Run(*searchers[omp_get_thread_num()][m], turned.image, turned.landmarks_px);
      }
      for (const auto& per_image : outcomes)
        for (const auto& [m, o] : per_image) tallies[m].Add(o, args.correct_below);
      for (const auto& m : methods) {
        fmt::print("  roll {:+4.0f}°  {:<22} {}\n", angle, m, tallies[m].Line());
        report["turned"][fs::path(folder).filename().string()][fmt::format("{:g}", angle)][m] = tallies[m].Json();
      }
    }
    all.insert(all.end(), chosen.begin(), chosen.end());
  }

  // (ii) AFLW2000-3D samples
  if (!args.aflw.empty() && fs::is_directory(args.aflw)) {
    std::vector<fs::path> mats;
    for (const auto& entry : fs::directory_iterator(args.aflw))
      if (entry.path().extension() == ".mat") mats.push_back(entry.path());
    std::sort(mats.begin(), mats.end());
    std::map<std::string, Tally> tallies;
    fmt::print("\n{}: {} samples\n", args.aflw, mats.size());
    for (const fs::path& mat : mats) {
      const AflwAnnotation a = ReadAflwMat(mat);
      if (a.image.empty()) continue;
      const cv::Mat image = ReadImage(a.image);
      // pt3d_68 is 0-based (3DDFA's Python convention); the .pts convention adds 1.
      const Landmarks2D truth = a.Landmarks2DPx().array() + 1.0;
      std::string line;
      for (const auto& m : methods) {
        const Outcome o = Run(*searchers[0][m], image, truth);
        tallies[m].Add(o, args.correct_below);
        line += fmt::format("  {} {}", m, o.found ? fmt::format("{:.4f}", o.error) : "none");
      }
      fmt::print("  {} (yaw {:+.0f}°, roll {:+.0f}°):{}\n", mat.stem().string(), a.yaw() * 180 / M_PI,
                 a.roll() * 180 / M_PI, line);
    }
    for (const auto& m : methods) {
      fmt::print("  {:<22} {}\n", m, tallies[m].Line());
      report["aflw"][m] = tallies[m].Json();
    }
  }

  // (iii) time per detection on 640×480 frames, on one thread or with OpenCV on --timing-opencv-threads
  if (args.timing_faces > 0 && !all.empty()) {
    report["timing_opencv_threads"] = args.timing_opencv_threads;
    // One thread: else OpenCV's workers would do part of the Haar work that thread CPU time misses; with
    // more, the wall time is what counts.
    const ScopedOpenCvThreads opencv_threads(args.timing_opencv_threads);
    const bool wall = args.timing_opencv_threads > 1;
    Rng rng(1);
    std::map<std::string, Tally> tallies;
    const cv::Size canvas(640, 480);
    const size_t step = std::max<size_t>(1, all.size() / static_cast<size_t>(args.timing_faces));
    int count = 0;
    for (size_t i = 0; i < all.size() && count < args.timing_faces; i += step, ++count) {
      const double eye = 55 + 30 * UniformDouble(rng);
      const double f = eye / OuterEyeCornerDistance(all[i].truth);
      const int w = static_cast<int>(all[i].image.cols * f), h = static_cast<int>(all[i].image.rows * f);
      const cv::Point at(UniformInt(rng, 0, std::max(0, canvas.width - w)),
                         UniformInt(rng, 0, std::max(0, canvas.height - h)));
      const detail::AnnotatedImage frame = detail::EmbedAnnotated(all[i].image, all[i].truth, eye, canvas, at);
      const detail::AnnotatedImage turned = detail::RotateAnnotated(frame.image, frame.landmarks_px, 30);
      // A "last tracked frame": the truth moved by 0.1 eye distances and turned by 5° about its centre.
      auto hint_for = [&](const Landmarks2D& truth) {
        FaceSearchHint hint = FaceSearchHint::FromLandmarks(truth);
        hint.centre_px += Eigen::Vector2d(0.1 * eye, -0.05 * eye);
        hint.roll_rad += 5 * M_PI / 180;
        return hint;
      };
      const FaceSearchHint hint = hint_for(frame.landmarks_px), turned_hint = hint_for(turned.landmarks_px);
      for (const auto& m : methods) {
        FaceSearch& s = *searchers[0][m];
        tallies[m + " upright, no hint"].Add(Run(s, frame.image, frame.landmarks_px, nullptr, wall),
                                             args.correct_below);
        tallies[m + " roll 30°, no hint"].Add(Run(s, turned.image, turned.landmarks_px, nullptr, wall),
                                              args.correct_below);
        if (m == "haar") continue;  // the paper's detector takes no hint
        tallies[m + " upright, hint"].Add(Run(s, frame.image, frame.landmarks_px, &hint, wall), args.correct_below);
        tallies[m + " roll 30°, hint"].Add(Run(s, turned.image, turned.landmarks_px, &turned_hint, wall),
                                           args.correct_below);
      }
    }
    fmt::print(
        "\n640×480 frames, faces at 55–85 px outer-eye distance, {} frames, {} (ms = median {} per detection incl. "
        "landmarks):\n",
        count, wall ? fmt::format("OpenCV on {} threads", args.timing_opencv_threads) : std::string("one thread"),
        wall ? "wall time" : "thread CPU");
    for (const auto& [name, t] : tallies) {
      fmt::print("  {:<36} {}  (mean {:.1f} ms)\n", name, t.Line(), Mean(t.ms));
      report["timing_640x480"][name] = t.Json();
      report["timing_640x480"][name]["clock"] = wall ? "wall" : "thread_cpu";
    }
  }
  if (!args.json.empty()) {
    WriteTextFileAtomically(args.json, report.dump(2) + "\n");
    fmt::print("wrote {}\n", args.json);
  }
}

const CommandRegistration registration(92, [](CLI::App& app) {
  CLI::App* group = GroupCommand(app, "bench", "Benchmarks at the paper's scale");
  auto args = std::make_shared<DetectBenchArgs>();
  CLI::App* detect = group->add_subcommand(
      "detect", "Face detection for (re-)initialisation: rates, landmark errors per roll angle, ms per 640×480 frame");
  detect
      ->add_option("--faces", args->faces,
                   "Comma-separated annotated face folders (image + .pts), e.g. the 300-W afw and helen-train")
      ->required();
  detect->add_option("--aflw", args->aflw, "Folder of AFLW2000-3D .mat + images (default: none, the part is skipped)");
  detect->add_option("--angles", args->angles, "Comma-separated in-plane turns in degrees")
      ->check(NumberListIn(-180, 180));
  detect->add_option(
      "--methods", args->methods,
      "Comma-separated: haar, search, search+hog, search+profile, search+norefine, search+noangles, "
      "search+noverify, search+verifyT (HOG verification threshold T), search+vsizeR / search+vcentreC "
      "(its size and centre tolerances), search+cverifyT (the coarse pass's threshold), search+coarse / "
      "search+coarseS / search+nocoarse, search+hogminP (HOG on, faces from P px), search+equalize / search+clahe / "
      "search+rawgrey (the Haar passes' contrast)");
  detect->add_option("--limit", args->limit, "Faces per folder (sampled evenly)")->check(IntegerIn(1, 1000000));
  detect->add_option("--timing-faces", args->timing_faces, "640×480 frames for the timing (0: none)")
      ->check(IntegerIn(0, 100000));
  detect->add_option("--threads", args->threads, "Threads for the rates (the timing: --timing-opencv-threads)")
      ->check(IntegerIn(1, kMaxThreads));
  detect
      ->add_option("--timing-opencv-threads", args->timing_opencv_threads,
                   "OpenCV's threads for the timing (1: one core, thread CPU time; more: wall time, as `gombf track` "
                   "searches with OpenCV on every core)")
      ->check(IntegerIn(1, kMaxThreads));
  detect->add_option("--correct-below", args->correct_below, "Error below which a found face counts as correct")
      ->check(PositiveUpTo(10));
  detect->add_option("--json", args->json, "Also write the figures as JSON");
  detect->callback([args] { RunDetectBench(*args); });
});

}  // namespace

}  // namespace gombf::cli
