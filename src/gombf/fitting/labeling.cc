#include "gombf/fitting/labeling.h"

#include <fmt/format.h>
#include <omp.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <set>

#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/core/random.h"
#include "gombf/core/thread_count.h"
#include "gombf/fitting/landmark_detector.h"
#include "gombf/io/aflw_mat.h"
#include "gombf/io/face_folder.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "gombf/render/overlay.h"

namespace gombf {

void LabelOptions::Validate() const {
  GOMBF_CHECK(threads >= 0, "label: --threads {} must be >= 0", threads);
  GOMBF_CHECK(limit >= 0, "label: --limit {} must be >= 0", limit);
  GOMBF_CHECK(contact_sheet_faces >= 1, "label: contact sheet needs at least one face, got {}", contact_sheet_faces);
  if (source == LabelSource::kDetect) detector.Validate();
  camera.Validate();
}

Distribution Distribution::Of(std::vector<double> values) {
  Distribution d;
  d.count = values.size();
  if (values.empty()) return d;
  std::sort(values.begin(), values.end());
  for (double v : values) d.mean += v / values.size();
  auto at = [&](double q) {
    return values[std::min(values.size() - 1, static_cast<size_t>(q * (values.size() - 1) + 0.5))];
  };
  d.median = at(0.5);
  d.p90 = at(0.9);
  d.max = values.back();
  return d;
}

namespace {

struct LabelItem {
  std::filesystem::path image;
  std::filesystem::path pts;  // may be empty
  std::filesystem::path mat;  // kMat only
};

std::string RelativeName(const std::filesystem::path& path, const std::filesystem::path& root) {
  const auto relative = path.lexically_relative(root);
  return (relative.empty() ? path : relative).generic_string();
}

std::vector<LabelItem> ListItems(const std::filesystem::path& root, LabelSource source) {
  std::vector<LabelItem> items;
  if (source == LabelSource::kMat) {
    GOMBF_CHECK(std::filesystem::is_directory(root), "label: {} is not a folder", root.string());
    for (const auto& entry : std::filesystem::recursive_directory_iterator(root)) {
      if (!entry.is_regular_file()) continue;
      std::string extension = entry.path().extension().string();
      std::transform(extension.begin(), extension.end(), extension.begin(), ::tolower);
      if (extension == ".mat") items.push_back({{}, {}, entry.path()});
    }
    std::sort(items.begin(), items.end(), [&](const LabelItem& a, const LabelItem& b) {
      return RelativeName(a.mat, root) < RelativeName(b.mat, root);
    });
    return items;
  }
  const FaceFolderListing listing = ListFaceFolder(root);
  for (const auto& face : listing.faces) items.push_back({face.image, face.pts, {}});
  if (source == LabelSource::kDetect) {
    for (const auto& image : listing.images_without_pts) items.push_back({image, {}, {}});
    std::sort(items.begin(), items.end(), [&](const LabelItem& a, const LabelItem& b) {
      return RelativeName(a.image, root) < RelativeName(b.image, root);
    });
  }
  return items;
}

// A human annotation is usable when its eye corners are apart and it lies on (or near) the image.
void CheckAnnotation(const Landmarks2D& landmarks, const cv::Mat& image) {
  GOMBF_CHECK(landmarks.allFinite(), "non-finite landmark coordinates");
  const double eye = OuterEyeCornerDistance(landmarks);
  GOMBF_CHECK(eye >= 2.0, "outer eye corners only {:.2f} px apart", eye);
  const double margin = 0.5 * std::max(image.cols, image.rows);
  const Eigen::Vector2d low = landmarks.rowwise().minCoeff(), high = landmarks.rowwise().maxCoeff();
  GOMBF_CHECK(
      low.x() > -margin && low.y() > -margin && high.x() < image.cols + margin && high.y() < image.rows + margin,
      "landmarks span ({:.0f}, {:.0f})–({:.0f}, {:.0f}), far outside the {}x{} image", low.x(), low.y(), high.x(),
      high.y(), image.cols, image.rows);
}

// The training sample of one fit: the image's camera, α, δ, θ, t, D, the target landmarks and residual.
TrainingSample SampleFromFit(const LandmarkFit& fit, const PinholeCamera& camera, const Landmarks2D& target,
                             const std::filesystem::path& image, const std::string& source) {
  TrainingSample sample;
  sample.image = image;
  sample.camera = camera;
  sample.identity = fit.identity;
  sample.expression = fit.motion.expression();
  sample.rotation = fit.motion.euler();
  sample.translation_cm = fit.motion.translation_cm();
  sample.displacement_px = fit.motion.displacement_px();
  sample.landmarks_px = target;
  sample.fit_residual = fit.summary.residual_share;
  sample.source = source;
  return sample;
}

// AFLW2000-3D's pt3d_68 (image x, y and depth) of the image flipped left-right.
Landmarks3D MirrorPoints3D(const Landmarks3D& points, int image_width, double pixel_origin) {
  const Landmarks2D mirrored_2d = MirrorLandmarks(points.topRows<2>(), image_width, pixel_origin);
  const auto& partner = MirroredLandmarkIndex();
  Landmarks3D mirrored;
  for (int i = 0; i < kNumLandmarks; ++i) {
    mirrored.col(i).head<2>() = mirrored_2d.col(i);
    mirrored(2, i) = points(2, partner[i]);
  }
  return mirrored;
}

struct ItemResult {
  std::optional<TrainingSample> sample;
  std::optional<TrainingSample> mirrored_sample;  // with LabelOptions::mirror
  std::string skip_reason;
  double fit_seconds = 0;
  bool annotated = false, face_found = false;
  bool interrupted = false;  // not attempted: a signal came first
  double detection_error = -1;
  cv::Mat overlay;  // kept for the contact sheet only
};

cv::Mat DrawOverlay(const cv::Mat& image, const FaceModel& model, const FaceWireframe& wireframe,
                    const LandmarkFit& fit, const Landmarks2D& target) {
  cv::Mat overlay = image.channels() == 3 ? image.clone() : cv::Mat();
  if (overlay.empty()) cv::cvtColor(image, overlay, cv::COLOR_GRAY2BGR);
  const Eigen::Matrix3Xf vertices = model.Vertices(fit.identity.cast<float>(), fit.motion.expression().cast<float>());
  const Eigen::Matrix3f R = fit.motion.R_cam_from_model().cast<float>();
  const Eigen::Matrix3Xf in_cam = (R * vertices).colwise() + fit.motion.translation_cm().cast<float>();
  // The wireframe at half opacity, so the face under it (eyes, mouth) stays visible for judging δ.
  cv::Mat wired = overlay.clone();
  WireframeStyle wire;
  wire.color = cv::Scalar(255, 200, 0);
  wireframe.Draw(wired, in_cam, fit.camera, wire);
  cv::addWeighted(wired, 0.45, overlay, 0.55, 0.0, overlay);
  const double radius = std::clamp(OuterEyeCornerDistance(target) / 60.0, 1.0, 3.0);
  LandmarkStyle target_style;
  target_style.color = cv::Scalar(0, 255, 0);
  target_style.radius_px = radius;
  DrawLandmarks(overlay, target, target_style);
  LandmarkStyle model_style;
  model_style.color = cv::Scalar(0, 0, 255);
  model_style.radius_px = radius * 0.7;
  DrawLandmarks(overlay, fit.projected_px, model_style);
  return overlay;
}

}  // namespace

LabelReport LabelImages(const FaceModel& model, const LandmarkBasis& basis, const std::filesystem::path& images_dir,
                        const LabelOptions& options) {
  options.Validate();
  const LandmarkFitter fitter(model, basis, options.fit);
  std::vector<LabelItem> items = ListItems(images_dir, options.source);
  if (options.limit > 0 && static_cast<int>(items.size()) > options.limit) items.resize(options.limit);
  const int N = static_cast<int>(items.size());
  const int threads = ResolveThreadCount(options.threads);

  std::unique_ptr<LandmarkDetector> landmark_detector;
  std::vector<std::unique_ptr<FaceDetector>> face_detectors(threads);
  if (options.source == LabelSource::kDetect) {
    landmark_detector = std::make_unique<LandmarkDetector>(options.shape_predictor.empty() ? DefaultShapePredictorPath()
                                                                                           : options.shape_predictor);
    for (auto& detector : face_detectors) detector = std::make_unique<FaceDetector>(options.detector);
  }
  const bool overlays = !options.overlay_dir.empty();
  FaceWireframe wireframe;
  std::set<int> sheet_items;
  if (overlays) {
    wireframe = FaceWireframe::Build(model);
    std::vector<int> order(N);
    for (int i = 0; i < N; ++i) order[i] = i;
    Rng rng(SeedForItem(options.seed, 0x5eed));
    for (int i = N - 1; i > 0; --i) std::swap(order[i], order[UniformInt(rng, 0, i)]);
    for (int i = 0; i < std::min(N, options.contact_sheet_faces); ++i) sheet_items.insert(order[i]);
  }
  const std::string source_name = options.source_name.empty()
                                      ? std::filesystem::absolute(images_dir).lexically_normal().filename().string()
                                      : options.source_name;

  std::vector<ItemResult> results(N);
  std::unique_ptr<Progress> progress;
  if (options.progress) progress = std::make_unique<Progress>("label " + source_name, N);
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (int i = 0; i < N; ++i) {
    ItemResult& result = results[i];
    LabelItem item = items[i];
    if (InterruptRequested()) {
      result.interrupted = true;
      continue;
    }
    try {
      std::optional<AflwAnnotation> mat;
      if (options.source == LabelSource::kMat) {
        try {
          mat = ReadAflwMat(item.mat);
        } catch (const Error& e) {
          throw Error(fmt::format("bad annotation: {}", e.what()));
        }
        GOMBF_CHECK(!mat->image.empty(), "unreadable image: no image beside {}", item.mat.string());
        item.image = mat->image;
      }
      cv::Mat image;
      try {
        image = ReadImage(item.image, ImageColor::kBgr);
      } catch (const Error& e) {
        throw Error(fmt::format("unreadable image: {}", e.what()));
      }
      std::optional<Landmarks2D> annotation;
      if (!item.pts.empty()) {
        try {
          annotation = ReadPts(item.pts);
          CheckAnnotation(*annotation, image);
        } catch (const Error& e) {
          if (options.source == LabelSource::kPts)
            throw Error(fmt::format("bad annotation: {}: {}", item.pts.string(), e.what()));
          annotation.reset();  // detection mode: the annotation only measures the detector
        }
      }
      Landmarks2D target;
      if (options.source == LabelSource::kPts) {
        target = *annotation;
      } else if (options.source == LabelSource::kMat) {
        target = mat->Landmarks2DPx();
        try {
          CheckAnnotation(target, image);
        } catch (const Error& e) {
          throw Error(fmt::format("bad annotation: {}: {}", item.mat.string(), e.what()));
        }
      } else {
        result.annotated = annotation.has_value();
        FaceDetector& detector = *face_detectors[omp_get_thread_num()];
        const auto box = detector.DetectLargest(image);
        if (!box) throw Error("no face found");
        result.face_found = true;
        target = landmark_detector->Detect(image, DlibBoxFromHaarBox(cv::Rect2d(*box)));
        if (annotation) result.detection_error = NormalizedLandmarkError(target, *annotation, LandmarkSubset::k66);
      }
      const PinholeCamera camera = options.camera.ForImage(image.cols, image.rows);
      const LandmarkFit fit =
          options.source == LabelSource::kMat ? fitter.Fit3D(mat->pt3d_68, target, camera) : fitter.Fit(target, camera);
      result.fit_seconds = fit.summary.cpu_seconds;
      const auto image_path = std::filesystem::absolute(item.image).lexically_normal();
      TrainingSample sample = SampleFromFit(fit, camera, target, image_path, source_name);
      if (options.mirror) {
        // The same face flipped left-right, in the same pixel convention: its camera is the mirrored one.
        const double origin = sample.pixel_origin;
        const Landmarks2D mirrored_target = MirrorLandmarks(target, image.cols, origin);
        PinholeCamera mirrored_camera = camera;
        mirrored_camera.cx = (image.cols - 1 + 2 * origin) - camera.cx;
        const LandmarkFit mirrored_fit =
            options.source == LabelSource::kMat
                ? fitter.Fit3D(MirrorPoints3D(mat->pt3d_68, image.cols, origin), mirrored_target, mirrored_camera)
                : fitter.Fit(mirrored_target, mirrored_camera);
        result.mirrored_sample = SampleFromFit(mirrored_fit, mirrored_camera, mirrored_target, image_path, source_name);
        result.mirrored_sample->mirrored = true;
        result.fit_seconds += mirrored_fit.summary.cpu_seconds;
      }
      result.sample = std::move(sample);
      if (overlays) {
        cv::Mat overlay = DrawOverlay(image, model, wireframe, fit, target);
        std::string name = RelativeName(item.image, images_dir);
        std::replace(name.begin(), name.end(), '/', '_');
        WriteImage(options.overlay_dir / (std::filesystem::path(name).stem().string() + ".jpg"), overlay, 90);
        if (sheet_items.count(i)) result.overlay = overlay;
      }
    } catch (const std::exception& e) {
      result.sample.reset();
      result.skip_reason = e.what();
    }
    items[i].image = item.image.empty() ? item.mat : item.image;
    if (progress) progress->Advance();
  }
  if (progress) progress->Finish();

  LabelReport report;
  report.images_considered = N;
  report.set.model_fingerprint = model.Fingerprint();
  report.set.expression_names = model.expression_names;
  std::vector<double> residuals, times, detection_errors;
  std::vector<cv::Mat> sheet;
  std::vector<std::string> captions;
  for (int i = 0; i < N; ++i) {
    ItemResult& result = results[i];
    if (result.annotated) {
      ++report.annotated_images;
      if (result.face_found) ++report.annotated_faces_found;
      if (result.detection_error >= 0) detection_errors.push_back(result.detection_error);
    }
    if (result.interrupted) {
      ++report.images_interrupted;
      continue;
    }
    if (!result.sample) {
      report.skipped.push_back({items[i].image, result.skip_reason});
      continue;
    }
    residuals.push_back(result.sample->fit_residual);
    times.push_back(1e3 * result.fit_seconds);
    if (!result.overlay.empty()) {
      sheet.push_back(result.overlay);
      captions.push_back(fmt::format("{} {:.1f}%", items[i].image.stem().string(), 100 * result.sample->fit_residual));
    }
    report.set.samples.push_back(std::move(*result.sample));
    if (result.mirrored_sample) report.set.samples.push_back(std::move(*result.mirrored_sample));
  }
  report.residual_share = Distribution::Of(residuals);
  report.fit_ms = Distribution::Of(times);
  report.detection_error = Distribution::Of(detection_errors);
  if (overlays && !sheet.empty()) {
    report.contact_sheet = options.overlay_dir / "contact_sheet.jpg";
    WriteImage(report.contact_sheet, ContactSheet(sheet, captions, 6, 256, 256), 90);
  }
  return report;
}

std::string FormatLabelReport(const LabelReport& report) {
  std::string text = fmt::format("images considered: {}\nlabelled: {}\nskipped: {}\n", report.images_considered,
                                 report.set.samples.size(), report.skipped.size());
  for (const auto& skip : report.skipped) text += fmt::format("  skipped {}: {}\n", skip.image.string(), skip.reason);
  if (report.images_interrupted > 0)
    text += fmt::format("not attempted (interrupted): {} of {} images\n", report.images_interrupted,
                        report.images_considered);
  const auto& r = report.residual_share;
  text += fmt::format(
      "fit residual before D (share of outer-eye distance): mean {:.4f}, median {:.4f}, p90 {:.4f}, max {:.4f}\n",
      r.mean, r.median, r.p90, r.max);
  const auto& t = report.fit_ms;
  text += fmt::format("fit CPU time per image (one core): mean {:.2f} ms, median {:.2f} ms, p90 {:.2f} ms\n", t.mean,
                      t.median, t.p90);
  if (report.annotated_images > 0) {
    const auto& d = report.detection_error;
    text += fmt::format(
        "detection on annotated images: faces found {}/{} ({:.1f}%); dlib landmark error (66-point, "
        "outer-eye normalised): mean {:.4f}, median {:.4f}, p90 {:.4f}\n",
        report.annotated_faces_found, report.annotated_images,
        100.0 * report.annotated_faces_found / report.annotated_images, d.mean, d.median, d.p90);
  }
  if (!report.contact_sheet.empty()) text += fmt::format("overlay contact sheet: {}\n", report.contact_sheet.string());
  return text;
}

}  // namespace gombf
