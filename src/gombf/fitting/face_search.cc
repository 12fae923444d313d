#include "gombf/fitting/face_search.h"

#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv/cv_image.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <spdlog/spdlog.h>

#include "gombf/core/enum_names.h"
#include "gombf/core/error.h"
#include "gombf/core/stopwatch.h"
#include "gombf/fitting/detail/frontal_face_detector.h"

namespace gombf {

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;
// dlib's HOG box relative to the Haar box (landmark_detector.h): 0.83 × its side, 0.07 sides lower.
constexpr double kHogSideOverHaar = 0.83;
constexpr double kHogBelowHaar = 0.07;
constexpr double kHogWindowPx = 80;  // the smallest face dlib's HOG detector finds without enlarging

Eigen::Matrix2d Rotation(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  return r;
}

cv::Mat Grey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

double EyeLineRoll(const Landmarks2D& landmarks) {
  const Eigen::Vector2d eye = landmarks.col(kLeftEyeOuterCorner) - landmarks.col(kRightEyeOuterCorner);
  return std::atan2(eye.y(), eye.x());
}

double WrapAngle(double angle) { return std::remainder(angle, 2 * std::numbers::pi); }

}  // namespace

// ---- hint ----

FaceSearchHint FaceSearchHint::FromLandmarks(const Landmarks2D& landmarks_px) {
  GOMBF_CHECK(landmarks_px.allFinite(), "face search hint: landmarks are not finite");
  FaceSearchHint hint;
  hint.roll_rad = EyeLineRoll(landmarks_px);
  hint.eye_distance_px = OuterEyeCornerDistance(landmarks_px);
  const Eigen::Vector2d mean = landmarks_px.rowwise().mean();
  const Eigen::Matrix2d upright = Rotation(-hint.roll_rad);
  Eigen::Matrix<double, 2, kNumLandmarks> u = upright * (landmarks_px.colwise() - mean);
  const Eigen::Vector2d low = u.rowwise().minCoeff(), high = u.rowwise().maxCoeff();
  hint.landmark_side_px = (high - low).maxCoeff();
  hint.centre_px = mean + Rotation(hint.roll_rad) * (0.5 * (low + high));
  return hint;
}

void FaceSearchHint::Validate() const {
  GOMBF_CHECK(centre_px.allFinite(), "face search hint: centre ({}, {}) is not finite", centre_px.x(), centre_px.y());
  GOMBF_CHECK(std::isfinite(landmark_side_px) && landmark_side_px > 1,
              "face search hint: landmark box side {} px must be > 1", landmark_side_px);
  GOMBF_CHECK(std::isfinite(eye_distance_px) && eye_distance_px > 0, "face search hint: eye distance {} px must be > 0",
              eye_distance_px);
  GOMBF_CHECK(std::isfinite(roll_rad), "face search hint: roll {} is not finite", roll_rad);
}

FaceCandidate ExpectedBoxFromHint(const FaceSearchHint& hint) {
  FaceCandidate box;
  box.side = kHaarFromLandmarkBoxScale * hint.landmark_side_px;
  box.roll_rad = hint.roll_rad;
  box.pass = FaceSearchPass::kHint;
  box.centre = (hint.centre_px - Eigen::Vector2d::Constant(kPtsPixelOrigin)) +
               Rotation(hint.roll_rad) * Eigen::Vector2d(0, -kHaarAboveLandmarkBoxCentre * hint.landmark_side_px);
  return box;
}

// ---- options ----

void FaceSearchOptions::Validate() const {
  detector.Validate();
  GOMBF_CHECK(std::isfinite(hint_roi_scale) && hint_roi_scale >= 1.2 && hint_roi_scale <= 6,
              "face search: hint ROI scale {} must be in [1.2, 6]", hint_roi_scale);
  GOMBF_CHECK(std::isfinite(hint_size_range) && hint_size_range > 1 && hint_size_range <= 4,
              "face search: hint size range {} must be in (1, 4]", hint_size_range);
  GOMBF_CHECK(std::isfinite(hint_face_px) && hint_face_px <= 256 && hint_face_px / hint_size_range >= 20,
              "face search: hint face size {} px must be at most 256 and at least 20 × the size range {}", hint_face_px,
              hint_size_range);
  GOMBF_CHECK(hint_face_px * hint_size_range <= hint_roi_scale * hint_face_px,
              "face search: the largest hinted box ({} × {} px) does not fit the ROI ({} × {} px)", hint_size_range,
              hint_face_px, hint_roi_scale, hint_face_px);
  for (double angle : fallback_angles_deg)
    GOMBF_CHECK(std::isfinite(angle) && angle != 0 && std::abs(angle) <= 90,
                "face search: fallback angle {}° must be non-zero and within ±90°", angle);
  GOMBF_CHECK(std::isfinite(fallback_min_face_px) && fallback_min_face_px >= detector.min_size_px,
              "face search: fallback min face {} px must be at least the detector's min size {} px",
              fallback_min_face_px, detector.min_size_px);
  GOMBF_CHECK(std::isfinite(coarse_scale) && coarse_scale >= 0.2 && coarse_scale <= 1,
              "face search: coarse scale {} must be in [0.2, 1] (1: no coarse pass)", coarse_scale);
  GOMBF_CHECK(std::isfinite(hog_min_face_px) && hog_min_face_px >= 30 && hog_min_face_px <= 400,
              "face search: HOG min face {} px must be in [30, 400]", hog_min_face_px);
  GOMBF_CHECK(std::isfinite(hog_threshold) && std::abs(hog_threshold) <= 2,
              "face search: HOG threshold {} must be in [-2, 2]", hog_threshold);
  GOMBF_CHECK(std::isfinite(verify_face_px) && verify_face_px >= 80 && verify_face_px <= 200,
              "face search: verification face size {} px must be in [80, 200] (HOG's window is 80 px)", verify_face_px);
  GOMBF_CHECK(std::isfinite(verify_threshold) && std::abs(verify_threshold) <= 2,
              "face search: verification threshold {} must be in [-2, 2]", verify_threshold);
  GOMBF_CHECK(std::isfinite(coarse_verify_threshold) && std::abs(coarse_verify_threshold) <= 2,
              "face search: coarse verification threshold {} must be in [-2, 2]", coarse_verify_threshold);
  GOMBF_CHECK(std::isfinite(verify_centre_fraction) && verify_centre_fraction > 0 && verify_centre_fraction <= 1,
              "face search: verification centre fraction {} must be in (0, 1]", verify_centre_fraction);
  GOMBF_CHECK(std::isfinite(verify_size_ratio) && verify_size_ratio > 1 && verify_size_ratio <= 2,
              "face search: verification size ratio {} must be in (1, 2]", verify_size_ratio);
  GOMBF_CHECK(std::isfinite(refine_roll_deg) && refine_roll_deg >= 0 && refine_roll_deg < 90,
              "face search: refine roll {}° must be in [0, 90)", refine_roll_deg);
  GOMBF_CHECK(std::isfinite(continue_size_ratio) && continue_size_ratio > 1,
              "face search: continue size ratio {} must be > 1", continue_size_ratio);
  if (profile) {
    FaceDetectorOptions p = detector;
    p.cascade = profile_cascade;
    p.ResolvedCascade();
  }
}

FaceSearchOptions FaceSearchOptions::UprightOnly(FaceDetectorOptions detector) {
  FaceSearchOptions options;
  options.detector = std::move(detector);
  options.fallback_angles_deg.clear();
  options.refine_roll_deg = 0;
  options.verify = false;
  options.hog = false;
  options.coarse_scale = 1;
  return options;
}

namespace {
constexpr std::array<EnumName<FaceSearchPass>, 5> kFaceSearchPassNames{{{FaceSearchPass::kHint, "hint"},
                                                                        {FaceSearchPass::kUpright, "upright"},
                                                                        {FaceSearchPass::kHog, "hog"},
                                                                        {FaceSearchPass::kProfile, "profile"},
                                                                        {FaceSearchPass::kRotated, "rotated"}}};
}  // namespace

// The names are literals, so the view's data is NUL-terminated.
const char* FaceSearchPassName(FaceSearchPass pass) { return NameOf(kFaceSearchPassNames, pass).data(); }

cv::Rect FaceCandidate::BoundingBox() const {
  const double half = 0.5 * side * (std::abs(std::cos(roll_rad)) + std::abs(std::sin(roll_rad)));
  const int x0 = static_cast<int>(std::lround(centre.x() - half + 0.5));
  const int y0 = static_cast<int>(std::lround(centre.y() - half + 0.5));
  const int x1 = static_cast<int>(std::lround(centre.x() + half + 0.5));
  const int y1 = static_cast<int>(std::lround(centre.y() + half + 0.5));
  return {x0, y0, x1 - x0, y1 - y0};
}

// ---- search frames ----

SearchFrame SearchFrame::Square(const Eigen::Vector2d& centre, double roll_rad, double scale, double side_px) {
  SearchFrame frame;
  frame.centre = centre;
  frame.roll_rad = roll_rad;
  frame.scale = scale;
  const int side = static_cast<int>(std::ceil(side_px));
  frame.size = cv::Size(side, side);
  frame.origin = Eigen::Vector2d::Constant(0.5 * (side - 1));
  return frame;
}

SearchFrame SearchFrame::WholeImage(cv::Size image, double roll_rad, double scale) {
  SearchFrame frame;
  frame.roll_rad = roll_rad;
  frame.scale = scale;
  frame.centre = Eigen::Vector2d(0.5 * (image.width - 1), 0.5 * (image.height - 1));
  const double c = std::abs(std::cos(roll_rad)), s = std::abs(std::sin(roll_rad));
  frame.size = cv::Size(static_cast<int>(std::ceil(scale * (image.width * c + image.height * s))),
                        static_cast<int>(std::ceil(scale * (image.width * s + image.height * c))));
  frame.origin = Eigen::Vector2d(0.5 * (frame.size.width - 1), 0.5 * (frame.size.height - 1));
  return frame;
}

Eigen::Vector2d SearchFrame::ToSearch(const Eigen::Vector2d& p) const {
  return scale * (Rotation(-roll_rad) * (p - centre)) + origin;
}

Eigen::Vector2d SearchFrame::ToOriginal(const Eigen::Vector2d& q) const {
  return centre + Rotation(roll_rad) * ((q - origin) / scale);
}

FaceCandidate SearchFrame::CandidateFromBox(const cv::Rect& box, FaceSearchPass pass) const {
  FaceCandidate c;
  c.centre = ToOriginal(Eigen::Vector2d(box.x + 0.5 * (box.width - 1), box.y + 0.5 * (box.height - 1)));
  c.side = std::max(box.width, box.height) / scale;
  c.roll_rad = roll_rad;
  c.pass = pass;
  return c;
}

cv::Mat SearchFrame::Warp(const cv::Mat& image) const {
  GOMBF_CHECK(size.width > 0 && size.height > 0 && scale > 0, "face search: empty search frame");
  // The part of the image the output covers (its corners mapped back), with a margin for interpolation.
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (double qx : {-0.5, size.width - 0.5})
    for (double qy : {-0.5, size.height - 0.5}) {
      const Eigen::Vector2d p = ToOriginal({qx, qy});
      x0 = std::min(x0, p.x()), y0 = std::min(y0, p.y()), x1 = std::max(x1, p.x()), y1 = std::max(y1, p.y());
    }
  const int margin = static_cast<int>(std::ceil(2.0 / std::min(scale, 1.0)));
  cv::Rect region(static_cast<int>(std::floor(x0)) - margin, static_cast<int>(std::floor(y0)) - margin, 0, 0);
  region.width = static_cast<int>(std::ceil(x1)) + margin + 1 - region.x;
  region.height = static_cast<int>(std::ceil(y1)) + margin + 1 - region.y;
  region &= cv::Rect(0, 0, image.cols, image.rows);
  if (region.empty()) region = cv::Rect(0, 0, std::min(image.cols, 1), std::min(image.rows, 1));
  cv::Mat source = image(region);
  double fx = 1, fy = 1;
  if (scale < 0.8) {
    const cv::Size small(std::max(1, static_cast<int>(std::lround(region.width * scale))),
                         std::max(1, static_cast<int>(std::lround(region.height * scale))));
    cv::Mat resized;
    cv::resize(source, resized, small, 0, 0, cv::INTER_AREA);
    fx = static_cast<double>(small.width) / region.width;
    fy = static_cast<double>(small.height) / region.height;
    source = resized;
  }
  // q = scale·R(−roll)·(p − centre) + origin, p = region.tl + ((p_small + 0.5) / f − 0.5).
  const Eigen::Matrix2d sr = scale * Rotation(-roll_rad);
  Eigen::Matrix2d linear = sr * Eigen::Vector2d(1 / fx, 1 / fy).asDiagonal();
  const Eigen::Vector2d shift(region.x + 0.5 / fx - 0.5, region.y + 0.5 / fy - 0.5);
  const Eigen::Vector2d offset = sr * (shift - centre) + origin;
  cv::Mat m =
      (cv::Mat_<double>(2, 3) << linear(0, 0), linear(0, 1), offset.x(), linear(1, 0), linear(1, 1), offset.y());
  cv::Mat out;
  cv::warpAffine(source, out, m, size, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

// ---- the search ----

struct FaceSearch::Impl {
  explicit Impl(const FaceSearchOptions& o) : frontal(o.detector) {
    if (o.profile) {
      FaceDetectorOptions p = o.detector;
      p.cascade = o.profile_cascade;
      profile.emplace(p);
    }
    if (o.hog || o.verify) hog = detail::SharedFrontalFaceDetector();  // decoded once per process
  }
  FaceDetector frontal;
  std::optional<FaceDetector> profile;
  dlib::frontal_face_detector hog;
};

FaceSearch::FaceSearch(const LandmarkDetector& landmark_detector, FaceSearchOptions options)
    : options_((options.Validate(), std::move(options))),
      landmark_detector_(&landmark_detector),
      impl_(std::make_unique<Impl>(options_)) {}

FaceSearch::~FaceSearch() = default;
FaceSearch::FaceSearch(FaceSearch&&) noexcept = default;
FaceSearch& FaceSearch::operator=(FaceSearch&&) noexcept = default;

std::vector<FaceCandidate> FaceSearch::HintCandidates(const cv::Mat& grey, const FaceSearchHint& hint) {
  const FaceCandidate expected = ExpectedBoxFromHint(hint);
  const SearchFrame roi = SearchFrame::Square(expected.centre, hint.roll_rad, options_.hint_face_px / expected.side,
                                              options_.hint_roi_scale * options_.hint_face_px);
  const int low = static_cast<int>(std::floor(options_.hint_face_px / options_.hint_size_range));
  const int high = static_cast<int>(std::ceil(options_.hint_face_px * options_.hint_size_range));
  std::vector<FaceCandidate> found;
  for (const cv::Rect& box : impl_->frontal.Detect(roi.Warp(grey), cv::Size(low, low), cv::Size(high, high)))
    found.push_back(roi.CandidateFromBox(box, FaceSearchPass::kHint));
  return found;
}

double FaceSearch::VerificationScore(const cv::Mat& grey, const FaceCandidate& candidate) {
  // The crop: the candidate upright at its centre, its Haar box scaled so HOG's box is verify_face_px wide,
  // with room for HOG's pyramid to find a face up to twice that.
  const double haar_side = options_.verify_face_px / kHogSideOverHaar;
  const SearchFrame crop =
      SearchFrame::Square(candidate.centre, candidate.roll_rad, haar_side / candidate.side, 2 * haar_side);
  const cv::Mat upright = crop.Warp(grey);
  std::vector<std::pair<double, dlib::rectangle>> detections;
  impl_->hog(dlib::cv_image<unsigned char>(upright), detections, options_.verify_threshold);
  // Where HOG puts this face: its box is kHogSideOverHaar of the Haar side, kHogBelowHaar Haar sides lower.
  const Eigen::Vector2d expected = crop.origin + Eigen::Vector2d(0, kHogBelowHaar * haar_side);
  double best = -std::numeric_limits<double>::infinity();
  for (const auto& [score, r] : detections) {
    const Eigen::Vector2d centre(0.5 * (r.left() + r.right()), 0.5 * (r.top() + r.bottom()));
    const double hog_side = static_cast<double>(std::max(r.width(), r.height()));
    const double ratio = std::max(hog_side, options_.verify_face_px) / std::min(hog_side, options_.verify_face_px);
    if ((centre - expected).norm() <= options_.verify_centre_fraction * options_.verify_face_px &&
        ratio <= options_.verify_size_ratio)
      best = std::max(best, score);
  }
  return best;
}

std::vector<FaceCandidate> FaceSearch::Verified(const cv::Mat& grey, std::vector<FaceCandidate> candidates,
                                                double min_score) {
  if (!options_.verify) return candidates;
  std::erase_if(candidates, [&](const FaceCandidate& c) {
    const double score = VerificationScore(grey, c);
    return score == -std::numeric_limits<double>::infinity() || score < min_score;
  });
  return candidates;
}

bool FaceSearch::FaceNearHint(const cv::Mat& image, const FaceSearchHint& hint) {
  GOMBF_CHECK(!image.empty() && image.depth() == CV_8U, "face search: expected a non-empty 8-bit image");
  hint.Validate();
  const cv::Mat grey = Grey(image);
  return !Verified(grey, HintCandidates(grey, hint)).empty();
}

std::vector<FaceCandidate> FaceSearch::Candidates(const cv::Mat& image, const FaceSearchHint* hint) {
  GOMBF_CHECK(!image.empty() && image.depth() == CV_8U, "face search: expected a non-empty 8-bit image");
  if (hint) hint->Validate();
  const cv::Mat grey = Grey(image);
  std::vector<FaceCandidate> found;
  size_t boxes_found = 0;  // boxes the current pass's detector returned, before verification
  auto add = [&](const std::vector<cv::Rect>& boxes, const SearchFrame& frame, FaceSearchPass pass) {
    for (const cv::Rect& box : boxes) found.push_back(frame.CandidateFromBox(box, pass));
    boxes_found += boxes.size();
  };
  // `-v` traces each pass's cost: where a (re-)initialisation's time goes.
  Stopwatch pass_clock(CpuClock::kThread);
  auto trace = [&](const char* pass) {
    if (spdlog::should_log(spdlog::level::debug))
      spdlog::debug("face search: {} pass {:.2f} ms CPU, {} boxes, {} kept", pass, 1e3 * pass_clock.CpuSeconds(),
                    boxes_found, found.size());
    boxes_found = 0;
    pass_clock.Restart();
  };

  // (a) the hint's region, upright, at the cascade's comfortable size
  if (hint) {
    std::vector<FaceCandidate> candidates = HintCandidates(grey, *hint);
    boxes_found = candidates.size();
    found = Verified(grey, std::move(candidates));
    trace("hint");
    if (!found.empty()) return found;
  }

  // (c) dlib's HOG detector on the whole frame (frontal, half-profile and rolled faces)
  auto hog_pass = [&] {
    // Scaled so faces of hog_min_face_px just reach HOG's 80 px window (enlarged below 80 px, down-scaled
    // above: fewer pixels to scan); boxes are mapped back (0-based centres).
    const double enlarge = kHogWindowPx / options_.hog_min_face_px;
    cv::Mat search = grey;
    if (enlarge != 1)
      cv::resize(grey, search, cv::Size(), enlarge, enlarge, enlarge > 1 ? cv::INTER_LINEAR : cv::INTER_AREA);
    const dlib::cv_image<unsigned char> view(search);
    for (const dlib::rectangle& r : impl_->hog(view, options_.hog_threshold)) {
      FaceCandidate c;
      c.side = static_cast<double>(std::max(r.width(), r.height())) / kHogSideOverHaar / enlarge;
      const Eigen::Vector2d centre = (Eigen::Vector2d(0.5 * (r.left() + r.right()), 0.5 * (r.top() + r.bottom())) +
                                      Eigen::Vector2d::Constant(0.5)) /
                                         enlarge -
                                     Eigen::Vector2d::Constant(0.5);
      c.centre = centre - Eigen::Vector2d(0, kHogBelowHaar * c.side);
      c.pass = FaceSearchPass::kHog;
      found.push_back(c);
      ++boxes_found;
    }
    trace("HOG");
    return !found.empty();
  };

  // (b) the full frame, upright: down-scaled first (large faces at a fraction of the cost); then (c) HOG,
  // which finds the rolled and half-profile faces of that size; then at full resolution only for the faces
  // too small for both. Without the coarse pass: the full-resolution pass, then HOG.
  SearchFrame identity;
  identity.size = grey.size();
  const int min_side = options_.detector.min_size_px;
  const bool coarse_first = options_.coarse_scale < 1;
  if (coarse_first) {
    const SearchFrame coarse = SearchFrame::WholeImage(grey.size(), 0, options_.coarse_scale);
    add(impl_->frontal.Detect(coarse.Warp(grey)), coarse, FaceSearchPass::kUpright);
    found = Verified(grey, std::move(found), options_.coarse_verify_threshold);
    trace("coarse upright");
    if (!found.empty()) return found;
    if (options_.hog && hog_pass()) return found;
    // Faces up to a little above the coarse pass's smallest (its boxes near the minimum are the unsure ones).
    const int largest = static_cast<int>(std::ceil(1.25 * min_side / options_.coarse_scale));
    add(impl_->frontal.Detect(grey, cv::Size(min_side, min_side), cv::Size(largest, largest)), identity,
        FaceSearchPass::kUpright);
  } else {
    add(impl_->frontal.Detect(grey), identity, FaceSearchPass::kUpright);
  }
  found = Verified(grey, std::move(found));
  trace("upright");
  if (!found.empty()) return found;
  if (!coarse_first && options_.hog && hog_pass()) return found;

  // (c) the profile cascade
  if (impl_->profile) {
    add(impl_->profile->Detect(grey), identity, FaceSearchPass::kProfile);
    cv::Mat mirrored;
    cv::flip(grey, mirrored, 1);
    std::vector<cv::Rect> boxes = impl_->profile->Detect(mirrored);
    for (cv::Rect& box : boxes) box.x = grey.cols - box.x - box.width;
    add(boxes, identity, FaceSearchPass::kProfile);
    trace("profile");
    if (!found.empty()) return found;
  }

  // (d) the full frame rotated (down-scaled), nearest the hint's roll first
  std::vector<double> angles = options_.fallback_angles_deg;
  if (hint) {
    const double roll_deg = hint->roll_rad / kDegree;
    std::stable_sort(angles.begin(), angles.end(),
                     [&](double a, double b) { return std::abs(a - roll_deg) < std::abs(b - roll_deg); });
  }
  const double scale = std::min(1.0, options_.detector.min_size_px / options_.fallback_min_face_px);
  for (double angle : angles) {
    const SearchFrame frame = SearchFrame::WholeImage(grey.size(), angle * kDegree, scale);
    add(impl_->frontal.Detect(frame.Warp(grey)), frame, FaceSearchPass::kRotated);
    found = Verified(grey, std::move(found));
    trace("rotated");
    if (!found.empty()) return found;
  }
  return found;
}

const FaceCandidate& FaceSearch::Choose(const std::vector<FaceCandidate>& candidates, const FaceSearchHint* hint,
                                        double continue_size_ratio) {
  GOMBF_CHECK(!candidates.empty(), "face search: no candidate to choose from");
  const FaceCandidate* chosen = &candidates.front();
  for (const FaceCandidate& c : candidates)
    if (c.side > chosen->side) chosen = &c;
  if (!hint) return *chosen;
  const FaceCandidate expected = ExpectedBoxFromHint(*hint);
  double best = std::numeric_limits<double>::infinity();
  for (const FaceCandidate& c : candidates) {
    const double ratio = std::max(c.side / expected.side, expected.side / c.side);
    if (ratio > continue_size_ratio) continue;
    const double distance = (c.centre - expected.centre).norm();
    if (distance < best) best = distance, chosen = &c;
  }
  return *chosen;
}

FoundFace FaceSearch::Landmarks(const cv::Mat& image, const FaceCandidate& candidate) const {
  FoundFace face;
  face.box = candidate;
  auto predict = [&](double roll, const Eigen::Vector2d& centre, double crop_side,
                     const std::optional<cv::Rect2d>& crop_dlib_box) {
    if (roll == 0 && !crop_dlib_box) {
      // Upright: on the image itself, exactly the paper's path (Haar box → DlibBoxFromHaarBox → dlib).
      const cv::Rect2d haar(centre.x() - 0.5 * candidate.side + 0.5, centre.y() - 0.5 * candidate.side + 0.5,
                            candidate.side, candidate.side);
      face.dlib_box = DlibBoxFromHaarBox(haar);
      face.landmarks_px = landmark_detector_->Detect(image, face.dlib_box);
      face.landmark_roll_rad = 0;
      return;
    }
    const SearchFrame crop = SearchFrame::Square(centre, roll, 1, crop_side);
    const cv::Mat upright = crop.Warp(image);
    cv::Rect2d box;
    if (crop_dlib_box) {
      box = *crop_dlib_box;
    } else {
      const double x = crop.origin.x() - 0.5 * candidate.side + 0.5;
      box = DlibBoxFromHaarBox(cv::Rect2d(x, x, candidate.side, candidate.side));
    }
    const Landmarks2D in_crop = landmark_detector_->Detect(upright, box);
    for (int i = 0; i < kNumLandmarks; ++i)
      face.landmarks_px.col(i) = crop.ToOriginal(in_crop.col(i) - Eigen::Vector2d::Constant(kPtsPixelOrigin)) +
                                 Eigen::Vector2d::Constant(kPtsPixelOrigin);
    const Eigen::Vector2d box_centre = crop.ToOriginal({box.x + 0.5 * box.width - 0.5, box.y + 0.5 * box.height - 0.5});
    face.dlib_box = cv::Rect2d(box_centre.x() - 0.5 * box.width + 0.5, box_centre.y() - 0.5 * box.height + 0.5,
                               box.width, box.height);
    face.landmark_roll_rad = roll;
  };
  predict(candidate.roll_rad, candidate.centre, 2.0 * candidate.side, std::nullopt);

  if (options_.refine_roll_deg > 0) {
    const double roll = EyeLineRoll(face.landmarks_px);
    if (std::abs(WrapAngle(roll - face.landmark_roll_rad)) > options_.refine_roll_deg * kDegree) {
      // Once more in a crop where these landmarks are upright, from the box they imply.
      const Landmarks2D zero_based = face.landmarks_px.array() - kPtsPixelOrigin;
      const Eigen::Vector2d centre = zero_based.rowwise().mean();
      const double side = 2.0 * candidate.side;
      const Eigen::Vector2d origin = Eigen::Vector2d::Constant(0.5 * (std::ceil(side) - 1));
      Landmarks2D upright;
      for (int i = 0; i < kNumLandmarks; ++i) upright.col(i) = Rotation(-roll) * (zero_based.col(i) - centre) + origin;
      const cv::Rect2d box = DlibBoxFromLandmarks(upright);
      if (box.width > 1 && box.width < side) predict(roll, centre, side, box);
    }
  }
  return face;
}

std::optional<FoundFace> FaceSearch::Find(const cv::Mat& image, const FaceSearchHint* hint) {
  const std::vector<FaceCandidate> candidates = Candidates(image, hint);
  if (candidates.empty()) return std::nullopt;
  const FaceCandidate* chosen = &Choose(candidates, hint, options_.continue_size_ratio);
  const Stopwatch landmarks_clock(CpuClock::kThread);
  FoundFace face = Landmarks(image, *chosen);
  spdlog::debug("face search: landmarks {:.2f} ms CPU", 1e3 * landmarks_clock.CpuSeconds());
  face.faces_found = static_cast<int>(candidates.size());
  return face;
}

}  // namespace gombf
