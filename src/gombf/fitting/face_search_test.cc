#include "gombf/fitting/face_search.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "gombf/core/error.h"
#include "gombf/fitting/detail/test_faces.h"
#include "gombf/fitting/initializer.h"
#include "gombf/io/face_folder.h"
#include "gombf/io/image_io.h"
#include "test_support.h"

namespace gombf {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

// A HELEN face the upright Haar pass finds (the first of the folder's listing).
detail::AnnotatedImage HelenFace(const std::filesystem::path& helen, int index = 0) {
  const auto faces = LoadFaceAnnotations(ListFaceFolder(helen));
  return {ReadImage(faces.at(index).image), faces.at(index).landmarks_px};
}

// The first HELEN face in a 640×480 frame, `eye_distance_px` between its outer eye corners.
detail::AnnotatedImage HelenFaceInFrame(const std::filesystem::path& helen, double eye_distance_px, cv::Point centre) {
  const detail::AnnotatedImage face = HelenFace(helen);
  return detail::EmbedAnnotated(face.image, face.landmarks_px, eye_distance_px, {640, 480}, centre);
}

// The face `search` finds in `frame`, checked to come from `pass` with landmarks within `max_error`.
std::optional<FoundFace> FindThrough(FaceSearch& search, const detail::AnnotatedImage& frame, FaceSearchPass pass,
                                     double max_error) {
  std::optional<FoundFace> found = search.Find(frame.image);
  EXPECT_TRUE(found.has_value());
  if (!found) return found;
  EXPECT_EQ(found->box.pass, pass);
  EXPECT_LT(NormalizedLandmarkError(found->landmarks_px, frame.landmarks_px), max_error);
  return found;
}

TEST(SearchFrame, MapsPointsAndBoxesBackKnownAnswer) {
  // A frame turned by 30° and scaled by 0.5 about (200, 150): a box centred on the mapped point
  // comes back centred on the point, with twice the side and the frame's roll.
  SearchFrame frame;
  frame.centre = {200, 150};
  frame.roll_rad = 30 * kDeg;
  frame.scale = 0.5;
  frame.size = cv::Size(300, 300);
  frame.origin = {149.5, 149.5};
  const Eigen::Vector2d p(260, 190);
  const Eigen::Vector2d q = frame.ToSearch(p);
  // By hand: d = (60, 40); R(−30°)·d = (60 cos30 + 40 sin30, −60 sin30 + 40 cos30) = (71.96, 4.64).
  EXPECT_NEAR(q.x(), 149.5 + 0.5 * (60 * std::cos(30 * kDeg) + 40 * std::sin(30 * kDeg)), 1e-9);
  EXPECT_NEAR(q.y(), 149.5 + 0.5 * (-60 * std::sin(30 * kDeg) + 40 * std::cos(30 * kDeg)), 1e-9);
  EXPECT_LT((frame.ToOriginal(q) - p).norm(), 1e-9);
  const cv::Rect box(static_cast<int>(q.x()) - 20, static_cast<int>(q.y()) - 20, 41, 41);
  const FaceCandidate c = frame.CandidateFromBox(box, FaceSearchPass::kRotated);
  const Eigen::Vector2d box_centre_in_frame(box.x + 20, box.y + 20);
  EXPECT_LT((c.centre - frame.ToOriginal(box_centre_in_frame)).norm(), 1e-9);
  EXPECT_DOUBLE_EQ(c.side, 82);
  EXPECT_DOUBLE_EQ(c.roll_rad, 30 * kDeg);

  // The warped pixels agree: a bright dot at p appears at ToSearch(p), also through the down-scaling.
  cv::Mat image(300, 400, CV_8UC1, cv::Scalar(0));
  cv::circle(image, cv::Point(260, 190), 3, cv::Scalar(255), cv::FILLED);
  for (double scale : {0.5, 1.0, 1.7}) {
    frame.scale = scale;
    const cv::Mat warped = frame.Warp(image);
    ASSERT_EQ(warped.size(), frame.size);
    cv::Mat blurred;
    cv::GaussianBlur(warped, blurred, cv::Size(0, 0), 2.0);
    cv::Point at;
    cv::minMaxLoc(blurred, nullptr, nullptr, nullptr, &at);
    const Eigen::Vector2d expected = frame.ToSearch(p);
    EXPECT_NEAR(at.x, expected.x(), 1.0) << "scale " << scale;
    EXPECT_NEAR(at.y, expected.y(), 1.0) << "scale " << scale;
  }
}

TEST(FaceSearchHint, FromLandmarksIsTurnInvariant) {
  Landmarks2D shape;
  for (int i = 0; i < kNumLandmarks; ++i) shape.col(i) = Eigen::Vector2d(100 + 1.3 * i, 200 + 20 * std::sin(i));
  shape.col(kRightEyeOuterCorner) = Eigen::Vector2d(120, 180);
  shape.col(kLeftEyeOuterCorner) = Eigen::Vector2d(180, 180);
  const FaceSearchHint upright = FaceSearchHint::FromLandmarks(shape);
  EXPECT_NEAR(upright.roll_rad, 0, 1e-12);
  EXPECT_NEAR(upright.eye_distance_px, 60, 1e-12);
  const Eigen::Vector2d pivot(150, 190);
  const double angle = 25 * kDeg;  // clockwise on the screen (y down): the roll grows by 25°
  Eigen::Matrix2d r;
  r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  const Landmarks2D turned = (r * (shape.colwise() - pivot)).colwise() + pivot;
  const FaceSearchHint hint = FaceSearchHint::FromLandmarks(turned);
  EXPECT_NEAR(hint.roll_rad, angle, 1e-9);
  EXPECT_NEAR(hint.landmark_side_px, upright.landmark_side_px, 1e-9);
  EXPECT_LT((hint.centre_px - (r * (upright.centre_px - pivot) + pivot)).norm(), 1e-9);
  FaceSearchHint bad = hint;
  bad.landmark_side_px = 0;
  EXPECT_THROW(bad.Validate(), Error);
}

TEST(FaceSearch, ChoosesTheFaceThatContinuesTheTrack) {
  FaceSearchHint hint;
  hint.centre_px = {101, 101 + kHaarAboveLandmarkBoxCentre * 100};  // expected Haar centre (100, 100), side 114
  hint.landmark_side_px = 100;
  hint.eye_distance_px = 60;
  const FaceCandidate expected = ExpectedBoxFromHint(hint);
  EXPECT_NEAR(expected.centre.x(), 100, 1e-9);
  EXPECT_NEAR(expected.centre.y(), 100, 1e-9);
  std::vector<FaceCandidate> candidates(3);
  candidates[0].centre = {400, 300}, candidates[0].side = 300;  // the largest, far away
  candidates[1].centre = {130, 90}, candidates[1].side = 110;   // near, similar size
  candidates[2].centre = {105, 100}, candidates[2].side = 30;   // nearest, far too small
  EXPECT_EQ(&FaceSearch::Choose(candidates, &hint, 1.6), &candidates[1]);
  EXPECT_EQ(&FaceSearch::Choose(candidates, nullptr, 1.6), &candidates[0]);
  candidates.erase(candidates.begin() + 1);
  EXPECT_EQ(&FaceSearch::Choose(candidates, &hint, 1.6), &candidates[0]);  // none continues: the largest
}

TEST(ScopedOpenCvThreads, SetsOpenCvsThreadsAndRestoresThem) {
  const int original = cv::getNumThreads();
  cv::setNumThreads(2);
  {
    const ScopedOpenCvThreads one_core(1);
    EXPECT_EQ(cv::getNumThreads(), 1);
    {
      const ScopedOpenCvThreads unchanged(0);  // 0 keeps what is set
      EXPECT_EQ(cv::getNumThreads(), 1);
    }
    EXPECT_EQ(cv::getNumThreads(), 1);
  }
  EXPECT_EQ(cv::getNumThreads(), 2);
  EXPECT_THROW(ScopedOpenCvThreads(-1), Error);
  cv::setNumThreads(original);
}

TEST(FaceSearchOptions, ValidatesUpFront) {
  FaceSearchOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.fallback_angles_deg = {20, 0};
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.hint_face_px = 24;  // 24 / 1.6 < the cascade's 20 px
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.continue_size_ratio = 1;
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.profile = true;
  o.profile_cascade = "no_such_cascade.xml";
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.fallback_min_face_px = 20;  // below the detector's 40 px minimum
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.verify_face_px = 60;  // below HOG's 80 px window
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.verify_threshold = std::nan("");
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.hog_min_face_px = 10;
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.coarse_verify_threshold = 3;
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.verify_size_ratio = 1;
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.verify_centre_fraction = 0;
  EXPECT_THROW(o.Validate(), Error);
}

// HOG verification: the face's own Haar box is confirmed; boxes of a cheek-sized patch of the same face
// (the false positives Haar gives on half-profile faces) and of a plain background are not.
TEST(FaceSearch, VerificationKeepsFacesAndDropsPartsOfFaces) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const detail::AnnotatedImage face = HelenFace(helen);
  const LandmarkDetector landmarks;
  FaceSearch search(landmarks);
  const cv::Mat grey = [&] {
    cv::Mat g;
    cv::cvtColor(face.image, g, cv::COLOR_BGR2GRAY);
    return g;
  }();
  FaceCandidate truth = ExpectedBoxFromHint(FaceSearchHint::FromLandmarks(face.landmarks_px));
  EXPECT_GT(search.VerificationScore(grey, truth), search.options().verify_threshold);
  // A box a third of the face's size on its cheek (below the outer eye corner, landmark 46).
  FaceCandidate cheek = truth;
  cheek.side = truth.side / 3;
  cheek.centre = face.landmarks_px.col(kLeftEyeOuterCorner) - Eigen::Vector2d::Constant(kPtsPixelOrigin) +
                 Eigen::Vector2d(-0.1 * truth.side, 0.25 * truth.side);
  EXPECT_EQ(search.VerificationScore(grey, cheek), -std::numeric_limits<double>::infinity());
  const cv::Mat flat(grey.size(), CV_8UC1, cv::Scalar(128));
  EXPECT_EQ(search.VerificationScore(flat, truth), -std::numeric_limits<double>::infinity());
}

// The first helen-train face turned by ±30°: found by the HOG pass (its filters include turned frontal
// faces; before HOG was on, by the rotated pass), measured error 0.0241 (+30°) / 0.0247 (−30°),
// earlier 0.0253 / 0.0232; the bound 0.06 leaves a margin of 2.4× (docs/fitting.md, "Face search").
TEST(FaceSearch, FindsAFaceTurnedBy30Degrees) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const detail::AnnotatedImage face = HelenFace(helen);
  const LandmarkDetector landmarks;
  for (double angle : {30.0, -30.0}) {
    const detail::AnnotatedImage turned = detail::RotateAnnotated(face.image, face.landmarks_px, angle);
    FaceSearch search(landmarks);
    const std::optional<FoundFace> found = search.Find(turned.image);
    ASSERT_TRUE(found.has_value()) << "angle " << angle;
    const double error = NormalizedLandmarkError(found->landmarks_px, turned.landmarks_px);
    std::printf("turned %+.0f°: pass %s, error %.4f\n", angle, FaceSearchPassName(found->box.pass), error);
    EXPECT_LT(error, 0.06) << "angle " << angle;
    EXPECT_NEAR(found->landmark_roll_rad, -angle * kDeg, 12 * kDeg) << "angle " << angle;
  }
}

// A webcam-sized face rolled by 30° and, elsewhere in the frame, a small upright face. HOG runs right
// after the coarse pass, before the full-resolution pass for small faces, so it finds the rolled face
// first; with the single full-resolution pass first (coarse_scale 1) the small face is found instead.
TEST(FaceSearch, HogFindsARolledFaceBeforeTheSmallFacePass) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const LandmarkDetector landmarks;
  const detail::AnnotatedImage upright_face = HelenFace(helen, 1);
  const detail::AnnotatedImage rolled = detail::RotateAnnotated(upright_face.image, upright_face.landmarks_px, 30);
  detail::AnnotatedImage frame = detail::EmbedAnnotated(rolled.image, rolled.landmarks_px, 70, {640, 480}, {10, 80});
  const detail::AnnotatedImage small = HelenFace(helen, 2);
  const double small_eye_px = 40;
  const detail::AnnotatedImage right =
      detail::EmbedAnnotated(small.image, small.landmarks_px, small_eye_px, {640, 480}, {430, 180});
  const double f = small_eye_px / OuterEyeCornerDistance(small.landmarks_px);
  const cv::Rect inside =
      cv::Rect(430, 180, static_cast<int>(small.image.cols * f), static_cast<int>(small.image.rows * f)) &
      cv::Rect(0, 0, 640, 480);
  right.image(inside).copyTo(frame.image(inside));

  FaceSearch search(landmarks);
  const std::optional<FoundFace> found = search.Find(frame.image);
  ASSERT_TRUE(found.has_value());
  std::printf("default: pass %s, side %.0f\n", FaceSearchPassName(found->box.pass), found->box.side);
  EXPECT_EQ(found->box.pass, FaceSearchPass::kHog);
  EXPECT_LT(NormalizedLandmarkError(found->landmarks_px, frame.landmarks_px), 0.08);

  FaceSearchOptions full_resolution_first;
  full_resolution_first.coarse_scale = 1;
  FaceSearch paper_order(landmarks, full_resolution_first);
  const std::optional<FoundFace> small_found = paper_order.Find(frame.image);
  ASSERT_TRUE(small_found.has_value());
  std::printf("coarse 1: pass %s, side %.0f\n", FaceSearchPassName(small_found->box.pass), small_found->box.side);
  EXPECT_EQ(small_found->box.pass, FaceSearchPass::kUpright);
  EXPECT_LT(NormalizedLandmarkError(small_found->landmarks_px, right.landmarks_px), 0.1);
}

// hog_min_face_px above HOG's 80 px window scans the frame down-scaled: a webcam-sized rolled face is still
// found by the HOG pass, with landmarks as good; a minimum above the face's size leaves it to a later pass.
TEST(FaceSearch, HogPassOnADownScaledFrameFindsFacesAboveItsMinimum) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const LandmarkDetector landmarks;
  const detail::AnnotatedImage face = HelenFace(helen, 1);
  const detail::AnnotatedImage rolled = detail::RotateAnnotated(face.image, face.landmarks_px, 30);
  const detail::AnnotatedImage frame =
      detail::EmbedAnnotated(rolled.image, rolled.landmarks_px, 75, {640, 480}, {120, 60});
  const auto find_with = [&](double hog_min_face_px) {
    FaceSearchOptions options;
    options.hog_min_face_px = hog_min_face_px;
    FaceSearch search(landmarks, options);
    return search.Find(frame.image);
  };
  const std::optional<FoundFace> full = find_with(80);
  const std::optional<FoundFace> scaled = find_with(110);
  ASSERT_TRUE(full.has_value() && scaled.has_value());
  EXPECT_EQ(full->box.pass, FaceSearchPass::kHog);
  EXPECT_EQ(scaled->box.pass, FaceSearchPass::kHog);
  // The same face: box centres within a tenth of its side, sides within 15%, landmarks as good.
  EXPECT_LT((scaled->box.centre - full->box.centre).norm(), 0.1 * full->box.side);
  EXPECT_NEAR(scaled->box.side / full->box.side, 1.0, 0.15);
  EXPECT_LT(NormalizedLandmarkError(scaled->landmarks_px, frame.landmarks_px), 0.08);
  // A HOG minimum far above this face's box: the HOG pass finds nothing, a rotated pass finds the face.
  const std::optional<FoundFace> later = find_with(300);
  ASSERT_TRUE(later.has_value());
  EXPECT_NE(later->box.pass, FaceSearchPass::kHog);
  EXPECT_LT(NormalizedLandmarkError(later->landmarks_px, frame.landmarks_px), 0.1);
}

TEST(FaceSearch, HintedSearchFindsTheFaceNearTheHint) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const LandmarkDetector landmarks;
  // Two faces in a 640×480 frame: a large one on the left and a small one (62 px eye distance),
  // rolled by 25°, on the right. The hint (the small face's landmarks, moved and turned a little)
  // must give the small one; without a hint the large one wins.
  const detail::AnnotatedImage big = HelenFace(helen, 1);
  const detail::AnnotatedImage small = HelenFace(helen, 2);
  detail::AnnotatedImage frame = detail::EmbedAnnotated(big.image, big.landmarks_px, 110, {640, 480}, {0, 60});
  const detail::AnnotatedImage turned_small = detail::RotateAnnotated(small.image, small.landmarks_px, -25);
  const detail::AnnotatedImage right =
      detail::EmbedAnnotated(turned_small.image, turned_small.landmarks_px, 62, {640, 480}, {400, 150});
  const cv::Rect pasted(
      400, 150, static_cast<int>(turned_small.image.cols * 62 / OuterEyeCornerDistance(turned_small.landmarks_px)),
      static_cast<int>(turned_small.image.rows * 62 / OuterEyeCornerDistance(turned_small.landmarks_px)));
  const cv::Rect inside = pasted & cv::Rect(0, 0, 640, 480);
  right.image(inside).copyTo(frame.image(inside));

  FaceSearchHint hint = FaceSearchHint::FromLandmarks(right.landmarks_px);
  hint.centre_px += Eigen::Vector2d(6, -4);
  hint.roll_rad -= 5 * kDeg;
  FaceSearch search(landmarks);
  const std::optional<FoundFace> near = search.Find(frame.image, &hint);
  ASSERT_TRUE(near.has_value());
  EXPECT_EQ(near->box.pass, FaceSearchPass::kHint);
  EXPECT_LT(NormalizedLandmarkError(near->landmarks_px, right.landmarks_px), 0.08);

  const std::optional<FoundFace> largest = search.Find(frame.image);
  ASSERT_TRUE(largest.has_value());
  EXPECT_GT(largest->box.side, near->box.side);
  EXPECT_GT((largest->box.centre - near->box.centre).norm(), 100);
}

TEST(FaceInitializer, UprightFacesKeepThePapersPath) {
  // No hint, upright face, one full-resolution pass (coarse_scale 1): the same box and landmarks as Haar +
  // DlibBoxFromHaarBox + dlib directly.
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const detail::AnnotatedImage face = HelenFace(helen);
  const LandmarkDetector landmarks;
  FaceDetector detector(FaceSearchOptions{}.detector);  // the search's cascade and contrast
  const std::optional<cv::Rect> haar = detector.DetectLargest(face.image);
  ASSERT_TRUE(haar.has_value());
  const Landmarks2D direct = landmarks.Detect(face.image, DlibBoxFromHaarBox(cv::Rect2d(*haar)));
  FaceSearchOptions full_resolution;
  full_resolution.coarse_scale = 1;
  FaceSearch search(landmarks, full_resolution);
  const std::optional<FoundFace> found = search.Find(face.image);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->box.pass, FaceSearchPass::kUpright);
  EXPECT_EQ(found->box.BoundingBox(), *haar);
  EXPECT_LT((found->landmarks_px - direct).cwiseAbs().maxCoeff(), 1e-9);

  // The coarse pass (the frame at half size) finds the same face, its box within a few pixels and its
  // landmarks about as accurate.
  FaceSearchOptions half_size;
  half_size.coarse_scale = 0.5;
  FaceSearch coarse(landmarks, half_size);
  const std::optional<FoundFace> quick = coarse.Find(face.image);
  ASSERT_TRUE(quick.has_value());
  EXPECT_LT((quick->box.centre - found->box.centre).norm(), 0.05 * found->box.side);
  EXPECT_NEAR(quick->box.side, found->box.side, 0.1 * found->box.side);
  EXPECT_LT(NormalizedLandmarkError(quick->landmarks_px, face.landmarks_px),
            NormalizedLandmarkError(found->landmarks_px, face.landmarks_px) + 0.01);
}

// With the coarse pass on, a face too small for it (Haar box below 2 × the 40 px minimum) is still found,
// at full resolution.
TEST(FaceSearch, SmallFacesAreFoundAtFullResolution) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const LandmarkDetector landmarks;
  // Outer-eye distance 32 px: a Haar box of about 60 px, 30 px at half size (below the cascade's 40 px).
  const detail::AnnotatedImage frame = HelenFaceInFrame(helen, 32, {250, 180});
  FaceSearchOptions no_hog;
  no_hog.coarse_scale = 0.5;
  no_hog.hog = false;     // so the Haar passes alone must find it
  no_hog.verify = false;  // HOG's 80 px window cannot confirm a face this small
  FaceSearch search(landmarks, no_hog);
  const std::optional<FoundFace> found = FindThrough(search, frame, FaceSearchPass::kUpright, 0.1);
  ASSERT_TRUE(found.has_value());
  EXPECT_LT(found->box.side, 80);
}

// The coarse pass's boxes must reach coarse_verify_threshold: a face of 90 px eye distance is taken from the
// half-size pass by default; when its score cannot reach the threshold, the passes after it (here dlib's
// HOG on the whole frame, as the box is too large for the full-resolution small-face pass) find it.
TEST(FaceSearch, CoarseBoxesBelowTheirThresholdAreLeftToTheLaterPasses) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const LandmarkDetector landmarks;
  const detail::AnnotatedImage frame = HelenFaceInFrame(helen, 90, {200, 150});
  FaceSearchOptions options;
  options.coarse_scale = 0.5;
  FaceSearch coarse(landmarks, options);
  const std::optional<FoundFace> quick = FindThrough(coarse, frame, FaceSearchPass::kUpright, 0.08);
  ASSERT_TRUE(quick.has_value());
  cv::Mat grey;
  cv::cvtColor(frame.image, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GE(coarse.VerificationScore(grey, quick->box), options.coarse_verify_threshold);

  options.coarse_verify_threshold = 2;  // above any HOG score
  FaceSearch strict(landmarks, options);
  FindThrough(strict, frame, FaceSearchPass::kHog, 0.08);
}

// The Haar passes' contrast (FaceDetectorOptions::contrast): a webcam-sized face on a smooth frame that
// is mostly a narrow band of bright grey, as the tracking benchmark's blurred borders are. Global
// equalisation spreads the background's few levels over the whole range and squeezes the face's into a
// few, and the cascade misses it (OpenCV 4.6: found on a plain frame and on darker or brighter bands, not
// on this one); CLAHE equalises each tile on its own, so the face keeps its contrast.
TEST(FaceSearch, TileEqualisationFindsAFaceOnASmoothBrightFrame) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  detail::AnnotatedImage frame = HelenFaceInFrame(helen, 70, {320, 240});
  const Eigen::Vector2d centre = frame.landmarks_px.rowwise().mean();
  const double radius = 1.3 * (frame.landmarks_px.col(45) - frame.landmarks_px.col(36)).norm();
  const auto found_with = [&](HaarContrast contrast) {
    FaceDetectorOptions options;
    options.contrast = contrast;
    FaceDetector detector(options);
    int found = 0;
    for (const cv::Rect& box : detector.Detect(frame.image))
      found += (Eigen::Vector2d(box.x + 0.5 * box.width, box.y + 0.5 * box.height) - centre).norm() < 0.5 * radius;
    return found;
  };
  for (HaarContrast contrast : {HaarContrast::kEqualize, HaarContrast::kClahe, HaarContrast::kNone})
    EXPECT_EQ(found_with(contrast), 1) << "plain frame, " << NameOf(kHaarContrastNames, contrast);
  // Everything outside the face's disc: a ramp from 180 to 244 grey levels across the frame.
  for (int y = 0; y < frame.image.rows; ++y)
    for (int x = 0; x < frame.image.cols; ++x)
      if (std::hypot(x - centre.x(), y - centre.y()) > radius)
        frame.image.at<cv::Vec3b>(y, x) = cv::Vec3b::all(static_cast<uint8_t>(180 + x / 10));
  EXPECT_EQ(found_with(HaarContrast::kClahe), 1);
  EXPECT_EQ(found_with(HaarContrast::kNone), 1);
  RecordProperty("global_equalisation_found", found_with(HaarContrast::kEqualize));  // 0 with OpenCV 4.6
}

}  // namespace
}  // namespace gombf
