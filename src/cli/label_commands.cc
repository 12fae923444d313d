// `gombf label` (labelling a folder of real images into a .gds training set) and `gombf fit` (one image).
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>

#include "cli/camera_options.h"
#include "cli/command_registry.h"
#include "cli/option_ranges.h"
#include "cli/output_options.h"
#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/fitting/initializer.h"
#include "gombf/fitting/labeling.h"
#include "gombf/io/frame_source.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "gombf/io/training_set.h"
#include "gombf/model/model_file.h"

namespace gombf::cli {

namespace {

struct FitArgs {
  int iterations = FitOptions{}.outer_iterations;
  double w1 = FitOptions{}.identity_weight;
  double w2 = FitOptions{}.expression_weight;
  double reference_eye_px = FitOptions{}.reference_eye_distance_px;
  int points = 66;
  int identities = -1;
  double tolerance = FitOptions{}.solver_tolerance;
  std::string cascade = FaceDetectorOptions{}.cascade.string();
  double scale_factor = FaceDetectorOptions{}.scale_factor;
  int neighbours = FaceDetectorOptions{}.min_neighbors;
  int min_size = FaceDetectorOptions{}.min_size_px;

  FitOptions Fit() const {
    GOMBF_CHECK(points == 66 || points == 68, "--points {} must be 66 (the paper) or 68", points);
    FitOptions options;
    options.outer_iterations = iterations;
    options.identity_weight = w1;
    options.expression_weight = w2;
    options.reference_eye_distance_px = reference_eye_px;
    options.subset = points == 68 ? LandmarkSubset::k68 : LandmarkSubset::k66;
    options.num_identities = identities;
    options.solver_tolerance = tolerance;
    return options;
  }
  FaceDetectorOptions Detector() const {
    FaceDetectorOptions options;
    options.cascade = cascade;
    options.scale_factor = scale_factor;
    options.min_neighbors = neighbours;
    options.min_size_px = min_size;
    return options;
  }
};

void AddFitOptions(CLI::App* command, FitArgs& args) {
  command->add_option("--iterations", args.iterations, "Coordinate-descent rounds of the fit (paper: 3)")
      ->check(IntegerIn(1, 100));
  command->add_option("--w1", args.w1, "Identity prior weight w1 on sum (alpha_i/sigma_i)^2 (paper: 10)")
      ->check(NumberIn(0, 1e6));
  command->add_option("--w2", args.w2, "Expression sparsity weight w2 on sum delta_j (paper: 1)")
      ->check(NumberIn(0, 1e6));
  command
      ->add_option("--reference-eye-px", args.reference_eye_px,
                   "Landmark term in pixels of a face with this outer-eye distance (0: image pixels)")
      ->check(NumberIn(0, 10000));
  command->add_option("--points", args.points, "Landmarks fitted: 66 (no inner mouth corners, the paper) or 68")
      ->check(IntegerOneOf({66, 68}));
  command->add_option("--identities", args.identities, "Fit the first N identity modes (-1: all)")
      ->check(IntegerIn(-1, 10000));
  command->add_option("--solver-tolerance", args.tolerance, "L-BFGS-B projected-gradient tolerance (preconditioned)")
      ->check(PositiveUpTo(1));
  command->add_option("--cascade", args.cascade, "Haar cascade file or name in /usr/share/opencv4/haarcascades");
  command->add_option("--scale-factor", args.scale_factor, "Haar pyramid step")->check(NumberIn(1.01, 1.99));
  command->add_option("--neighbours", args.neighbours, "Haar min neighbours")->check(IntegerIn(0, 100));
  command->add_option("--min-face", args.min_size, "Smallest face side searched, px")->check(IntegerIn(8, 100000));
}

struct LabelArgs {
  std::string model, images, out, overlay, source_name, frames_dir;
  bool detect = false, mat = false, quiet = false, mirror = false, overwrite = false;
  int threads = 0, limit = 0, sheet = 24, every = 1;
  uint64_t seed = 1;
  FitArgs fit;
  CameraArgs camera;
};

// A video given as --images: every Nth frame is written as a JPEG (the .gds refers to image files) and
// the frames are labelled by detection.
std::filesystem::path ExtractVideoFrames(const LabelArgs& args) {
  GOMBF_CHECK(args.every >= 1, "label: --every {} must be >= 1", args.every);
  const std::filesystem::path dir = args.frames_dir.empty()
                                        ? std::filesystem::path(args.out).replace_extension(".frames")
                                        : std::filesystem::path(args.frames_dir);
  auto source = OpenVideoFile(args.images);
  PrepareOutputFolder(dir, "--frames-dir", args.overwrite, {{"frame_*.jpg", "*.partial.*"}}, {args.images, args.model});
  Frame frame;
  int written = 0;
  while (source->Next(frame) && !InterruptRequested()) {
    if (frame.index % args.every != 0) continue;
    if (args.limit > 0 && written >= args.limit) break;
    WriteImage(dir / fmt::format("frame_{:06d}.jpg", frame.index), frame.image_bgr, 95);
    ++written;
  }
  GOMBF_CHECK(written > 0, "label: no frames read from {}", args.images);
  fmt::print("extracted {} frames of {} into {}\n", written, source->Description(), dir.string());
  return dir;
}

// What `label --overlay DIR` writes: one .jpg per image and contact_sheet.jpg.
const OutputFolderLayout kOverlayLayout{{"*.jpg", "*.partial.*"}};

void RunLabel(const LabelArgs& input) {
  GOMBF_CHECK(!(input.detect && input.mat), "label: --detect and --mat exclude each other");
  LabelArgs args = input;
  const auto inputs = InputPaths({{args.model, args.images, args.camera.calibration}});
  CheckOutputFile(args.out, "--out", inputs);
  if (!args.overlay.empty()) {
    CheckOutputFolder(args.overlay, "--overlay", args.overwrite, kOverlayLayout, inputs);
    // The image folder is searched recursively: overlays inside it would be labelled by the next run.
    GOMBF_CHECK(!std::filesystem::is_directory(args.images) || !IsWithinFolder(args.overlay, args.images),
                "--overlay {}: lies inside the --images folder {}, whose images are searched recursively; choose a "
                "folder outside it",
                args.overlay, args.images);
  }
  if (std::filesystem::is_regular_file(args.images)) {
    GOMBF_CHECK(!args.mat, "label: --mat needs a folder of .mat files, {} is a file", args.images);
    if (args.source_name.empty()) args.source_name = std::filesystem::path(args.images).stem().string();
    args.images = ExtractVideoFrames(args).string();
    args.detect = true;
  }
  const FaceModel model = ReadFaceModel(args.model);
  const LandmarkBasis basis(model);
  LabelOptions options;
  options.source = args.mat ? LabelSource::kMat : args.detect ? LabelSource::kDetect : LabelSource::kPts;
  options.fit = args.fit.Fit();
  options.detector = args.fit.Detector();
  options.threads = args.threads;
  options.limit = args.limit;
  options.source_name = args.source_name;
  options.overlay_dir = args.overlay;
  options.contact_sheet_faces = args.sheet;
  options.seed = args.seed;
  options.progress = !args.quiet;
  options.camera = args.camera.Spec();
  options.mirror = args.mirror;
  if (!args.overlay.empty()) PrepareOutputFolder(args.overlay, "--overlay", args.overwrite, kOverlayLayout, inputs);
  const LabelReport report = LabelImages(model, basis, args.images, options);
  const bool complete = report.images_interrupted == 0;
  GOMBF_CHECK(!report.set.samples.empty(), "label: no image in {} could be labelled ({} considered, {} skipped{})",
              args.images, report.images_considered, report.skipped.size(),
              complete ? "" : fmt::format(", {} not attempted: interrupted", report.images_interrupted));
  // Cut short by a signal: the samples so far are kept, never under the final name (a set that looks
  // finished). A signal after the last image leaves a complete set, written under the final name.
  const std::filesystem::path out = complete ? std::filesystem::path(args.out) : InterruptedOutputPath(args.out);
  WriteTrainingSet(out, report.set);
  std::fputs(FormatLabelReport(report).c_str(), stdout);
  fmt::print(
      "wrote {} samples to {}{}\n", report.set.samples.size(), out.string(),
      complete ? ""
               : fmt::format(" (interrupted after {} of {} images: the set is incomplete and {} was not written)",
                             report.images_considered - report.images_interrupted, report.images_considered, args.out));
}

struct FitImageArgs {
  std::string image, pts, model, out;
  FitArgs fit;
  CameraArgs camera;
};

void RunFit(const FitImageArgs& args) {
  if (!args.out.empty())
    CheckOutputFile(args.out, "--out", InputPaths({{args.image, args.pts, args.model, args.camera.calibration}}));
  const CameraSpec camera_spec = args.camera.Spec();  // a bad option fails before the model loads
  const FaceModel model = ReadFaceModel(args.model);
  const LandmarkBasis basis(model);
  const LandmarkFitter fitter(model, basis, args.fit.Fit());
  const cv::Mat image = ReadImage(args.image, ImageColor::kBgr);
  const PinholeCamera camera = camera_spec.ForImage(image.cols, image.rows);
  Landmarks2D landmarks;
  nlohmann::json detection = nullptr;
  if (!args.pts.empty()) {
    landmarks = ReadPts(args.pts);
  } else {
    const LandmarkDetector landmark_detector;
    FaceInitializer initializer(fitter, landmark_detector, args.fit.Detector());
    const auto face = initializer.Detect(image);
    GOMBF_CHECK(face.has_value(), "no face found in {}", args.image);
    landmarks = face->landmarks_px;
    detection = {{"haar_box", {face->haar_box.x, face->haar_box.y, face->haar_box.width, face->haar_box.height}},
                 {"faces_found", face->faces_found}};
  }
  const LandmarkFit fit = fitter.Fit(landmarks, camera);
  nlohmann::json expression = nlohmann::json::object();
  for (int j = 0; j < model.num_expressions(); ++j)
    if (fit.motion.expression()[j] > 0.01) expression[model.expression_names[j]] = fit.motion.expression()[j];
  auto to_list = [](const auto& values) {
    std::vector<double> list(values.data(), values.data() + values.size());
    return list;
  };
  nlohmann::json result = {
      {"image", args.image},
      {"landmarks_from", args.pts.empty() ? "haar+dlib" : args.pts},
      {"detection", detection},
      {"camera",
       {{"focal_length_px", camera.focal_length_px},
        {"cx", camera.cx},
        {"cy", camera.cy},
        {"width", camera.width},
        {"height", camera.height}}},
      {"rotation_deg",
       {{"yaw", Degrees(fit.motion.rotation()[0])},
        {"pitch", Degrees(fit.motion.rotation()[1])},
        {"roll", Degrees(fit.motion.rotation()[2])}}},
      {"translation_cm", to_list(fit.motion.translation_cm())},
      {"identity", to_list(fit.identity)},
      {"expression_above_0.01", expression},
      {"expression", to_list(fit.motion.expression())},
      {"displacement_px", to_list(fit.motion.displacement_px())},
      {"landmarks_px", to_list(landmarks)},
      {"projected_px", to_list(fit.projected_px)},
      {"residual_px", fit.summary.residual_px},
      {"residual_share_of_eye_distance", fit.summary.residual_share},
      {"energy", fit.summary.energy},
      {"solver_iterations", fit.summary.solver_iterations},
      {"fit_ms", 1e3 * fit.summary.seconds},
      {"fit_cpu_ms", 1e3 * fit.summary.cpu_seconds},
  };
  if (!args.out.empty()) {
    WriteTextFileAtomically(args.out, result.dump(2) + "\n");  // checked against the inputs above
    fmt::print(
        "fit {}: yaw {:.1f} pitch {:.1f} roll {:.1f} deg, residual {:.2f} px ({:.2f}% of the outer-eye "
        "distance), {:.1f} ms -> {}\n",
        args.image, Degrees(fit.motion.rotation()[0]), Degrees(fit.motion.rotation()[1]),
        Degrees(fit.motion.rotation()[2]), fit.summary.residual_px, 100 * fit.summary.residual_share,
        1e3 * fit.summary.seconds, args.out);
  } else {
    std::fputs((result.dump(2) + "\n").c_str(), stdout);
  }
}

const CommandRegistration registration(40, [](CLI::App& app) {
  auto label = std::make_shared<LabelArgs>();
  CLI::App* command = app.add_subcommand(
      "label",
      "Label real face images (human .pts, .mat 3D labels, or Haar+dlib) by fitting the face model: a .gds set");
  command->add_option("--model", label->model, "Face model .gfm")->required();
  command
      ->add_option("--images", label->images,
                   "Folder of images (searched recursively), or a video file (frames labelled by detection)")
      ->required();
  command->add_option("--every", label->every, "Video input: label every Nth frame")->check(IntegerIn(1, 1000000));
  command->add_option("--frames-dir", label->frames_dir, "Video input: where the frames go (default: OUT.frames)");
  command
      ->add_option("--out", label->out,
                   "Output .gds training set (written when labelling is complete; after Ctrl-C or SIGTERM the "
                   "samples so far go to OUT.interrupted.gds)")
      ->required();
  command->add_flag("--detect", label->detect,
                    "Landmarks from Haar + dlib instead of the .pts (also labels images without .pts; a .pts, where "
                    "present, measures the detector)");
  command->add_flag("--mirror", label->mirror,
                    "Also label every image flipped left-right (a second, mirrored sample per image)");
  command->add_flag("--mat", label->mat, "300W-3D / AFLW2000-3D .mat labels (pt3d_68): the 3D fit variant");
  command->add_option("--overlay", label->overlay,
                      "Write an overlay per image and contact_sheet.jpg into this folder (empty or new, or see "
                      "--overwrite; not inside --images)");
  AddOverwriteFlag(command, label->overwrite)
      ->description(
          "With --overlay (or a video's --frames-dir): write into a non-empty folder, first deleting the "
          ".jpg files gombf writes there (other files are kept)");
  command->add_option("--sheet", label->sheet, "Random faces on the overlay contact sheet")->check(IntegerIn(1, 10000));
  command->add_option("--seed", label->seed, "Seed for the contact sheet's choice of faces")->check(Seed());
  AddThreadsOption(command, label->threads);
  command->add_option("--limit", label->limit, "Label only the first N images (listing order; 0: all)")
      ->check(IntegerIn(0, 100000000));
  command->add_option("--source", label->source_name, "Source name stored per sample (default: the folder name)");
  command->add_flag("-q,--quiet", label->quiet, "No progress bar");
  AddFitOptions(command, label->fit);
  AddCameraOptions(command, label->camera);
  command->callback([label] { RunLabel(*label); });

  auto fit = std::make_shared<FitImageArgs>();
  CLI::App* fit_command = app.add_subcommand("fit", "Fit the face model to one image's landmarks (.pts or Haar+dlib)");
  fit_command->add_option("image", fit->image, "Image file")->required();
  fit_command->add_option("--pts", fit->pts, "iBUG .pts landmarks (default: detect with Haar + dlib)");
  fit_command->add_option("--model", fit->model, "Face model .gfm")->required();
  fit_command->add_option("--out", fit->out, "Write the result as JSON to this file (default: print it)");
  AddFitOptions(fit_command, fit->fit);
  AddCameraOptions(fit_command, fit->camera);
  fit_command->callback([fit] { RunFit(*fit); });
});

}  // namespace

}  // namespace gombf::cli
