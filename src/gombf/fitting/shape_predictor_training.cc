#include "gombf/fitting/shape_predictor_training.h"

#include <dlib/image_processing/shape_predictor.h>
#include <dlib/image_processing/shape_predictor_trainer.h>
#include <dlib/opencv/cv_image.h>
#include <dlib/serialize.h>
#include <fmt/format.h>
#include <omp.h>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/core/stopwatch.h"
#include "gombf/core/thread_count.h"
#include "gombf/fitting/detail/dlib_conversions.h"
#include "gombf/fitting/face_detector.h"
#include "gombf/io/face_folder.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "gombf/io/training_set.h"

namespace gombf {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <typename T>
void CheckRange(T value, T low, T high, const char* name) {
  GOMBF_CHECK(value >= low && value <= high, "shape predictor training: {} {} must be in {}..{}", name, value, low,
              high);
}

// A face of a folder, chosen for training or evaluation, with its annotation read.
struct ListedFace {
  std::filesystem::path image;
  std::optional<Landmarks2D> landmarks;  // empty: the .pts could not be used (reason in `skip`)
  std::string skip;
};

// The faces of the folders in listing order (folders in the order given), filtered by the hold-out.
// Annotations are read one by one, so a bad .pts skips its face by name instead of failing the folder.
std::vector<ListedFace> SelectFaces(const std::vector<std::filesystem::path>& folders, HoldoutSelection selection,
                                    int limit_per_folder, size_t* faces_listed,
                                    std::vector<std::filesystem::path>* held_out) {
  std::vector<ListedFace> selected;
  for (const auto& folder : folders) {
    const FaceFolderListing listing = ListFaceFolder(folder);
    if (faces_listed) *faces_listed += listing.faces.size();
    int taken = 0;
    for (const FaceFolderEntry& face : listing.faces) {
      const bool in_holdout = IsHeldOutImage(face.image);
      if ((selection == HoldoutSelection::kTrainingOnly && in_holdout) ||
          (selection == HoldoutSelection::kHoldoutOnly && !in_holdout)) {
        if (held_out && in_holdout) held_out->push_back(face.image);
        continue;
      }
      if (limit_per_folder > 0 && taken >= limit_per_folder) continue;
      ++taken;
      ListedFace item{face.image, std::nullopt, {}};
      try {
        item.landmarks = ReadPts(face.pts);
      } catch (const Error& e) {
        item.skip = fmt::format("bad annotation: {}", e.what());
      }
      selected.push_back(std::move(item));
    }
  }
  return selected;
}

// An annotation is usable when it is finite, its eye corners are apart and its box lies (mostly) on the
// image: dlib reads pixels outside the image as black, which a few faces at the border may need.
std::string AnnotationProblem(const Landmarks2D& landmarks, const cv::Mat& image) {
  if (!landmarks.allFinite()) return "bad annotation: non-finite landmark coordinates";
  const double eye = OuterEyeCornerDistance(landmarks);
  if (eye < 2.0) return fmt::format("bad annotation: outer eye corners only {:.2f} px apart", eye);
  const cv::Rect2d box = DlibBoxFromLandmarks(landmarks);
  const cv::Rect2d on_image = box & cv::Rect2d(0, 0, image.cols, image.rows);
  if (on_image.area() < 0.5 * box.area())
    return fmt::format("face box ({:.0f}, {:.0f}) {:.0f}x{:.0f} lies mostly outside the {}x{} image", box.x, box.y,
                       box.width, box.height, image.cols, image.rows);
  return {};
}

// The grey image as track-vs-dlib gives it to dlib (BGR decode, then cv::cvtColor).
cv::Mat ReadGrey(const std::filesystem::path& path) {
  const cv::Mat bgr = ReadImage(path, ImageColor::kBgr);
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

// Decoded faces, in order; failures become skip reasons.
struct DecodedFace {
  std::filesystem::path image;
  cv::Mat grey;
  Landmarks2D landmarks = Landmarks2D::Zero();
  std::string skip;
};

std::vector<DecodedFace> DecodeFaces(const std::vector<ListedFace>& faces, int threads, const std::string& label,
                                     bool progress_on) {
  std::vector<DecodedFace> decoded(faces.size());
  std::unique_ptr<Progress> progress;
  if (progress_on) progress = std::make_unique<Progress>(label, faces.size());
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (size_t i = 0; i < faces.size(); ++i) {
    DecodedFace& d = decoded[i];
    d.image = faces[i].image;
    if (!faces[i].landmarks) {
      d.skip = faces[i].skip;
    } else {
      d.landmarks = *faces[i].landmarks;
      try {
        d.grey = ReadGrey(faces[i].image);
        d.skip = AnnotationProblem(d.landmarks, d.grey);
      } catch (const std::exception& e) {  // no exception may leave the OpenMP loop
        d.skip = fmt::format("unreadable image: {}", e.what());
      }
      if (!d.skip.empty()) d.grey.release();
    }
    if (progress) progress->Advance();
  }
  if (progress) progress->Finish();
  return decoded;
}

dlib::full_object_detection DlibObject(const Landmarks2D& landmarks_pts, const cv::Rect2d& box) {
  std::vector<dlib::point> parts(kNumLandmarks);
  for (int i = 0; i < kNumLandmarks; ++i) parts[i] = detail::DlibPartFromPts(landmarks_pts.col(i));
  return dlib::full_object_detection(detail::DlibRectangle(box), parts);
}

// The Haar detection on the annotated face: the one overlapping the annotation's Haar-convention box most,
// with IoU at least 0.3 (a detection of someone else, or of nothing, does not count).
std::optional<cv::Rect2d> HaarBoxOnFace(FaceDetector& detector, const cv::Mat& grey, const Landmarks2D& truth) {
  const cv::Rect2d expected = HaarBoxFromLandmarks(truth);
  double best = 0.3;
  std::optional<cv::Rect2d> found;
  for (const cv::Rect& haar : detector.Detect(grey)) {
    const cv::Rect2d candidate(haar);
    const double overlap = (candidate & expected).area();
    const double iou = overlap / (candidate.area() + expected.area() - overlap);
    if (iou >= best) {
      best = iou;
      found = candidate;
    }
  }
  return found;
}

double Median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + mid));
}
double Mean(const std::vector<double>& values) {
  if (values.empty()) return kNaN;
  double sum = 0;
  for (double v : values) sum += v;
  return sum / values.size();
}

}  // namespace

void ShapePredictorTrainingOptions::Validate() const {
  GOMBF_CHECK(!face_folders.empty(), "shape predictor training: no face folder given");
  for (const auto& folder : face_folders)
    GOMBF_CHECK(std::filesystem::is_directory(folder), "shape predictor training: face folder {} is not a folder",
                folder.string());
  CheckRange(cascade_depth, 1, 100, "cascade_depth");
  CheckRange(num_trees_per_cascade_level, 1, 100000, "num_trees_per_cascade_level");
  CheckRange(tree_depth, 1, 12, "tree_depth");
  GOMBF_CHECK(nu > 0 && nu <= 1, "shape predictor training: nu {} must be in (0, 1]", nu);
  CheckRange(oversampling_amount, 1, 1000, "oversampling_amount");
  CheckRange(feature_pool_size, 2, 100000, "feature_pool_size");
  GOMBF_CHECK(lambda > 0 && std::isfinite(lambda), "shape predictor training: lambda {} must be positive", lambda);
  CheckRange(num_test_splits, 1, 100000, "num_test_splits");
  GOMBF_CHECK(feature_pool_region_padding > -0.5 && std::isfinite(feature_pool_region_padding),
              "shape predictor training: feature_pool_region_padding {} must be above -0.5",
              feature_pool_region_padding);
  CheckRange(threads, 0, 256, "threads");
  GOMBF_CHECK(limit >= 0, "shape predictor training: limit {} must be 0 (all faces) or positive", limit);
}

ShapePredictorTrainingSummary TrainShapePredictor(const ShapePredictorTrainingOptions& options,
                                                  const std::filesystem::path& output) {
  options.Validate();
  GOMBF_CHECK(!output.empty(), "shape predictor training: no output file given");
  const Stopwatch clock;
  ShapePredictorTrainingSummary summary;
  summary.output = output;
  summary.threads = ResolveThreadCount(options.threads);

  const std::vector<ListedFace> listed = SelectFaces(
      options.face_folders, options.exclude_holdout ? HoldoutSelection::kTrainingOnly : HoldoutSelection::kAll,
      options.limit, &summary.faces_listed, &summary.held_out);
  summary.held_out_left_out = summary.held_out.size();
  std::vector<DecodedFace> decoded = DecodeFaces(listed, summary.threads, "train-dlib decode", options.progress);

  // Images (and their mirrors) as dlib views of the cv::Mats, one object per image.
  std::vector<cv::Mat> images;
  std::vector<std::vector<dlib::full_object_detection>> objects;
  std::vector<Landmarks2D> truths;  // per image, .pts convention
  for (DecodedFace& face : decoded) {
    if (!face.skip.empty()) {
      summary.skipped.push_back({face.image, face.skip});
      continue;
    }
    ++summary.images_used;
    images.push_back(face.grey);
    truths.push_back(face.landmarks);
    if (options.mirror) {
      cv::Mat flipped;
      cv::flip(face.grey, flipped, 1);
      images.push_back(flipped);
      truths.push_back(MirrorLandmarks(face.landmarks, face.grey.cols, kPtsPixelOrigin));
    }
  }
  summary.samples = images.size();
  // Each sample's box (Haar on the mirrored image too: the cascade is not symmetric).
  std::vector<cv::Rect2d> boxes(images.size());
  std::vector<char> from_haar(images.size(), 0);
  {
    std::vector<std::unique_ptr<FaceDetector>> detectors;
    if (options.boxes == TrainingBoxSource::kHaarElseAnnotation)
      for (int t = 0; t < summary.threads; ++t) detectors.push_back(std::make_unique<FaceDetector>());
#pragma omp parallel for schedule(dynamic) num_threads(summary.threads)
    for (size_t i = 0; i < images.size(); ++i) {
      std::optional<cv::Rect2d> haar;
      if (!detectors.empty()) haar = HaarBoxOnFace(*detectors[omp_get_thread_num()], images[i], truths[i]);
      boxes[i] = haar ? DlibBoxFromHaarBox(*haar) : DlibBoxFromLandmarks(truths[i]);
      from_haar[i] = haar.has_value();
    }
  }
  for (size_t i = 0; i < images.size(); ++i) {
    objects.push_back({DlibObject(truths[i], boxes[i])});
    (from_haar[i] ? summary.haar_boxes : summary.annotation_boxes) += 1;
  }
  if (images.empty()) {
    std::string folders;
    for (const auto& folder : options.face_folders) folders += (folders.empty() ? "" : ", ") + folder.string();
    Fail("shape predictor training: no usable face in {} ({} listed, {} held out, {} skipped)", folders,
         summary.faces_listed, summary.held_out_left_out, summary.skipped.size());
  }
  std::vector<dlib::cv_image<unsigned char>> views;
  views.reserve(images.size());
  for (const cv::Mat& image : images) views.emplace_back(image);

  dlib::shape_predictor_trainer trainer;
  trainer.set_cascade_depth(options.cascade_depth);
  trainer.set_num_trees_per_cascade_level(options.num_trees_per_cascade_level);
  trainer.set_tree_depth(options.tree_depth);
  trainer.set_nu(options.nu);
  trainer.set_oversampling_amount(options.oversampling_amount);
  trainer.set_feature_pool_size(options.feature_pool_size);
  trainer.set_lambda(options.lambda);
  trainer.set_num_test_splits(options.num_test_splits);
  trainer.set_feature_pool_region_padding(options.feature_pool_region_padding);
  trainer.set_random_seed(std::to_string(options.seed));
  trainer.set_num_threads(summary.threads);
  if (options.progress) {
    trainer.be_verbose();
    spdlog::info(
        "train-dlib: {} samples ({} images{}), {} held out, {} skipped; boxes: {} from Haar, {} from the annotation; "
        "cascade {} × {} trees of depth {}, oversampling {}, {} threads (dlib's trainer cannot stop between trees: "
        "Ctrl-C twice ends the run, nothing is written)",
        summary.samples, summary.images_used, options.mirror ? ", each also mirrored" : "", summary.held_out_left_out,
        summary.skipped.size(), summary.haar_boxes, summary.annotation_boxes, options.cascade_depth,
        options.num_trees_per_cascade_level, options.tree_depth, options.oversampling_amount, summary.threads);
  }
  const Stopwatch train_clock;
  dlib::shape_predictor predictor;
  try {
    predictor = trainer.train(views, objects);
  } catch (const std::exception& e) {
    Fail("shape predictor training: dlib's trainer failed: {}", e.what());
  }
  summary.training_seconds = train_clock.WallSeconds();
  GOMBF_CHECK(!InterruptRequested(), "shape predictor training: interrupted; {} was not written", output.string());

  std::ostringstream bytes;
  dlib::serialize(predictor, bytes);
  const std::string data = bytes.str();
  WriteFileAtomically(output, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(data.data()), data.size()));
  if (options.progress)
    spdlog::info("train-dlib: wrote {} ({:.1f} MB) after {:.0f} s of training", output.string(), data.size() / 1e6,
                 summary.training_seconds);

  summary.training_error_mean = summary.training_error_median = kNaN;
  if (options.evaluate_training_error) {
    // Through the written file and LandmarkDetector, the path every user of the file takes.
    const LandmarkDetector written(output);
    std::vector<double> errors(images.size());
#pragma omp parallel for schedule(dynamic) num_threads(summary.threads)
    for (size_t i = 0; i < images.size(); ++i)
      errors[i] = NormalizedLandmarkError(written.Detect(images[i], boxes[i]), truths[i]);
    summary.training_error_mean = Mean(errors);
    summary.training_error_median = Median(errors);
  }
  summary.seconds = clock.WallSeconds();
  return summary;
}

std::string FormatTrainingSummary(const ShapePredictorTrainingSummary& summary) {
  std::string text = fmt::format(
      "faces listed: {}\nheld out (left out): {}\nskipped: {}\nimages used: {}\ntraining samples: {}\n"
      "boxes: {} from the Haar detection, {} from the annotation\n",
      summary.faces_listed, summary.held_out_left_out, summary.skipped.size(), summary.images_used, summary.samples,
      summary.haar_boxes, summary.annotation_boxes);
  for (const SkippedFace& skip : summary.skipped)
    text += fmt::format("  skipped {}: {}\n", skip.image.string(), skip.reason);
  if (std::isfinite(summary.training_error_mean))
    text += fmt::format("training error (66 points, own training samples and boxes): mean {:.4f}, median {:.4f}\n",
                        summary.training_error_mean, summary.training_error_median);
  text += fmt::format("training time: {:.1f} s on {} threads (whole run {:.1f} s)\nwrote {}\n",
                      summary.training_seconds, summary.threads, summary.seconds, summary.output.string());
  return text;
}

void StillEvaluationOptions::Validate() const {
  GOMBF_CHECK(threads >= 0, "shape predictor evaluation: threads {} must be 0 (all cores) or positive", threads);
  GOMBF_CHECK(eye_distance_px == 0 || (eye_distance_px >= 10 && eye_distance_px <= 1000),
              "shape predictor evaluation: eye distance {} px must be 0 (as is) or in 10..1000", eye_distance_px);
}

StillEvaluation EvaluateShapePredictorOnStills(const LandmarkDetector& predictor,
                                               const std::vector<std::filesystem::path>& face_folders,
                                               const StillEvaluationOptions& options) {
  options.Validate();
  GOMBF_CHECK(!face_folders.empty(), "shape predictor evaluation: no face folder given");
  const std::vector<ListedFace> listed = SelectFaces(face_folders, options.selection, 0, nullptr, nullptr);
  const int workers = ResolveThreadCount(options.threads);
  std::vector<DecodedFace> decoded = DecodeFaces(listed, workers, "eval-dlib decode", false);
  std::vector<std::unique_ptr<FaceDetector>> detectors;  // one per thread (not thread-safe)
  if (options.box == StillBox::kHaar)
    for (int t = 0; t < workers; ++t) detectors.push_back(std::make_unique<FaceDetector>());
  StillEvaluation result;
  std::vector<std::optional<StillFaceError>> errors(decoded.size());
  std::vector<char> haar_missed(decoded.size(), 0);
#pragma omp parallel for schedule(dynamic) num_threads(workers)
  for (size_t i = 0; i < decoded.size(); ++i) {
    DecodedFace& face = decoded[i];
    if (!face.skip.empty()) continue;
    cv::Mat grey = face.grey;
    Landmarks2D truth = face.landmarks;
    if (options.eye_distance_px > 0) {
      const double s = options.eye_distance_px / OuterEyeCornerDistance(truth);
      const cv::Size size(std::max(1, static_cast<int>(std::lround(grey.cols * s))),
                          std::max(1, static_cast<int>(std::lround(grey.rows * s))));
      cv::Mat resized;
      cv::resize(grey, resized, size, 0, 0, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
      // OpenCV maps pixel centres: x0' = (x0 + 0.5)·sx − 0.5 (0-based), here in the .pts convention.
      const double sx = static_cast<double>(size.width) / grey.cols, sy = static_cast<double>(size.height) / grey.rows;
      for (int k = 0; k < kNumLandmarks; ++k) {
        truth(0, k) = (truth(0, k) - kPtsPixelOrigin + 0.5) * sx - 0.5 + kPtsPixelOrigin;
        truth(1, k) = (truth(1, k) - kPtsPixelOrigin + 0.5) * sy - 0.5 + kPtsPixelOrigin;
      }
      grey = resized;
    }
    cv::Rect2d box = DlibBoxFromLandmarks(truth);
    if (options.box == StillBox::kHaar) {
      const std::optional<cv::Rect2d> found = HaarBoxOnFace(*detectors[omp_get_thread_num()], grey, truth);
      if (!found) {
        haar_missed[i] = 1;
        continue;
      }
      box = DlibBoxFromHaarBox(*found);
    }
    const Landmarks2D predicted = predictor.Detect(grey, box);
    errors[i] = StillFaceError{face.image, NormalizedLandmarkError(predicted, truth),
                               NormalizedLandmarkError(predicted, truth, LandmarkSubset::k68)};
  }
  std::vector<double> e66, e68;
  for (size_t i = 0; i < decoded.size(); ++i) {
    if (!errors[i]) {
      result.skipped.push_back(
          {decoded[i].image, haar_missed[i] ? "no Haar face on the annotated face" : decoded[i].skip});
      result.haar_misses += haar_missed[i];
      continue;
    }
    result.faces.push_back(*errors[i]);
    e66.push_back(errors[i]->error_66);
    e68.push_back(errors[i]->error_68);
  }
  result.mean_66 = Mean(e66);
  result.median_66 = Median(e66);
  result.mean_68 = Mean(e68);
  result.median_68 = Median(e68);
  return result;
}

}  // namespace gombf
