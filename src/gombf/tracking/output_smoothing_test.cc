#include "gombf/tracking/output_smoothing.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "error_message.h"
#include "gombf/geometry/rotation.h"

namespace gombf {
namespace {

using testing::ErrorMessageOf;

constexpr double kFrameMs = 1000.0 / 30;
constexpr int kExpressions = 5;

// A tracked frame at 30 fps: δ all `weight`, yaw `yaw` rad, t = (x, 0, 60) cm, the landmarks a 60 px wide
// grid shifted by `x` px.
FrameResult Frame(int64_t number, double x, double weight = 0.2, double yaw = 0.0,
                  ResultOrigin source = ResultOrigin::kTracked) {
  FrameResult r;
  r.frame_number = number;
  r.timestamp_ms = (number - 1) * kFrameMs;
  r.success = true;
  r.source = source;
  r.motion = MotionVector(kExpressions);
  r.motion.expression().setConstant(weight);
  r.motion.rotation() = Eigen::Vector3d(yaw, 0.1, -0.05);
  r.motion.translation_cm() = Eigen::Vector3d(x, 0, 60);
  for (int i = 0; i < kNumLandmarks; ++i) r.landmarks_px.col(i) = Eigen::Vector2d(300 + x + (i % 10) * 6.0, 200 + i);
  r.motion.displacement_px().setConstant(x);
  return r;
}

TEST(OneEuroFilter, AlphaIsTheExponentialLowPassOfTheCutoff) {
  // α = 1 / (1 + τ/T_e), τ = 1/(2π f_c): at f_c = 1/(2π) Hz and T_e = 1 s, α = 1/2.
  EXPECT_NEAR(OneEuroAlpha(1 / (2 * std::numbers::pi), 1.0), 0.5, 1e-12);
  EXPECT_GT(OneEuroAlpha(10, 1.0 / 30), OneEuroAlpha(1, 1.0 / 30));
}

TEST(OneEuroFilter, ConstantInputPassesUnchanged) {
  OneEuroFilter filter({.min_cutoff_hz = 1, .beta = 0.5, .derivative_cutoff_hz = 1}, 2);
  const Eigen::VectorXd x = Eigen::Vector4d(1.5, -2, 300, 7);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(filter.Filter(x, 1.0 / 30), x) << "sample " << i;
}

TEST(OneEuroFilter, StepConvergesWithTheLowPassTimeConstant) {
  // β = 0: a plain low-pass at min_cutoff. After a unit step, sample n has 1 − (1 − α)^n.
  const OneEuroParameters p{.min_cutoff_hz = 1, .beta = 0, .derivative_cutoff_hz = 1};
  OneEuroFilter filter(p);
  const double dt = 1.0 / 30, alpha = OneEuroAlpha(1, dt);
  filter.Filter(Eigen::VectorXd::Zero(1), dt);
  double value = 0;
  for (int n = 1; n <= 90; ++n) {
    value = filter.Filter(Eigen::VectorXd::Ones(1), dt)[0];
    EXPECT_NEAR(value, 1 - std::pow(1 - alpha, n), 1e-12);
  }
  EXPECT_GT(value, 0.99);  // 3 s at 30 fps
}

TEST(OneEuroFilter, UsesTheTimeStepItIsGiven) {
  // The same signal at 60 fps moves further per second than at 30 fps per sample: the time constant is in
  // seconds, not samples.
  const OneEuroParameters p{.min_cutoff_hz = 1, .beta = 0, .derivative_cutoff_hz = 1};
  OneEuroFilter at30(p), at60(p);
  at30.Filter(Eigen::VectorXd::Zero(1), 0);
  at60.Filter(Eigen::VectorXd::Zero(1), 0);
  double v30 = 0, v60 = 0;
  for (int n = 0; n < 30; ++n) v30 = at30.Filter(Eigen::VectorXd::Ones(1), 1.0 / 30)[0];
  for (int n = 0; n < 60; ++n) v60 = at60.Filter(Eigen::VectorXd::Ones(1), 1.0 / 60)[0];
  EXPECT_NEAR(v30, v60, 0.01);  // both after one second
}

// Mean lag (in samples) of the filter behind a ramp of `speed` units per second at 30 fps, after settling.
double RampLag(double beta, double speed) {
  OneEuroFilter filter({.min_cutoff_hz = 1, .beta = beta, .derivative_cutoff_hz = 1});
  const double dt = 1.0 / 30;
  double lag = 0;
  for (int n = 0; n < 120; ++n) {
    const double x = speed * n * dt;
    const double y = filter.Filter(Eigen::VectorXd::Constant(1, x), dt)[0];
    if (n == 119) lag = (x - y) / (speed * dt);
  }
  return lag;
}

TEST(OneEuroFilter, HigherBetaLagsLessOnARamp) {
  const double lag0 = RampLag(0, 2), lag1 = RampLag(1, 2), lag10 = RampLag(10, 2);
  // β = 0: the low-pass lag of a ramp, τ/T_e = 30/(2π) ≈ 4.8 samples (minus one for the x̂ update).
  EXPECT_NEAR(lag0, 1 / OneEuroAlpha(1, 1.0 / 30) - 1, 0.05);
  EXPECT_LT(lag1, lag0);
  EXPECT_LT(lag10, lag1);
  EXPECT_LT(lag10, 0.5);
}

TEST(OneEuroFilter, PointSpeedIsDirectionFree) {
  // A point moving diagonally is filtered like one moving along x at the same speed.
  OneEuroFilter along({.min_cutoff_hz = 1, .beta = 1, .derivative_cutoff_hz = 1}, 2);
  OneEuroFilter diagonal({.min_cutoff_hz = 1, .beta = 1, .derivative_cutoff_hz = 1}, 2);
  for (int n = 0; n < 20; ++n) {
    const double s = 3.0 * n;
    const Eigen::VectorXd a = along.Filter(Eigen::Vector2d(s, 0), 1.0 / 30);
    const Eigen::VectorXd d = diagonal.Filter(Eigen::Vector2d(s, s) / std::sqrt(2.0), 1.0 / 30);
    EXPECT_NEAR(a.norm(), d.norm(), 1e-9);
  }
}

// Lag (in samples) and the residual of alternating ±`noise` jitter, of a filter on a ramp of 60 units/s.
struct RampResult {
  double lag = 0, jitter = 0;
};
RampResult FilterRamp(const OneEuroParameters& p, double noise) {
  OneEuroFilter filter(p);
  const double dt = 1.0 / 30, speed = 60;
  RampResult result;
  for (int n = 0; n < 150; ++n) {
    const double truth = speed * n * dt, jitter = (n % 2 ? noise : -noise);
    const double y = filter.Filter(Eigen::VectorXd::Constant(1, truth + jitter), dt)[0];
    if (n >= 100) result.jitter = std::max(result.jitter, std::abs(y - truth));
    if (n == 149) result.lag = (truth - y) / (speed * dt);
  }
  return result;
}

TEST(OneEuroFilter, PredictionFollowsARampWithoutLagAndStillCutsJitter) {
  OneEuroParameters plain{.min_cutoff_hz = 1, .beta = 0.01, .derivative_cutoff_hz = 4};
  OneEuroParameters predicting = plain;
  predicting.predict = true;
  // Without jitter: the plain filter lags the ramp by samples, the predicting one not at all once its
  // speed estimate has settled.
  EXPECT_GT(FilterRamp(plain, 0).lag, 1.0);
  EXPECT_NEAR(FilterRamp(predicting, 0).lag, 0, 1e-6);
  // With ±1 jitter around the ramp: the predicting filter's output stays within a fraction of it.
  const RampResult jittery = FilterRamp(predicting, 1.0);
  EXPECT_LT(jittery.jitter, 0.5);
  EXPECT_NEAR(jittery.lag, 0, 0.3);
}

TEST(OneEuroFilter, PredictionConvergesAfterAStepAndPassesAConstant) {
  OneEuroFilter filter({.min_cutoff_hz = 2, .beta = 1, .derivative_cutoff_hz = 16, .predict = true});
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(2), one = Eigen::VectorXd::Ones(2);
  for (int n = 0; n < 10; ++n) EXPECT_EQ(filter.Filter(zero, 1.0 / 30), zero);
  Eigen::VectorXd y;
  for (int n = 0; n < 90; ++n) y = filter.Filter(one, 1.0 / 30);
  EXPECT_NEAR(y[0], 1, 1e-3);  // the overshoot of the prediction dies away
  EXPECT_NEAR(y[1], 1, 1e-3);
}

TEST(RotationOneEuroFilter, PredictionFollowsASteadyTurnWithoutLag) {
  // Yaw turning 3° per frame for 150 frames: the plain filter trails by degrees, the predicting one not
  // once its angular velocity has settled.
  const OneEuroParameters plain{.min_cutoff_hz = 1, .beta = 0.01, .derivative_cutoff_hz = 4};
  OneEuroParameters predicting = plain;
  predicting.predict = true;
  RotationOneEuroFilter a(plain), b(predicting);
  double lag_a = 0, lag_b = 0;
  for (int n = 0; n < 150; ++n) {
    const Eigen::Matrix3d raw = RotationFromEuler({Radians(3.0 * n), Radians(10.0), 0});
    lag_a = Degrees(RotationAngleBetween(a.Filter(raw, 1.0 / 30), raw));
    lag_b = Degrees(RotationAngleBetween(b.Filter(raw, 1.0 / 30), raw));
  }
  EXPECT_GT(lag_a, 3.0);
  EXPECT_LT(lag_b, 0.01);
}

// The 68 points of a fixed face shape moved by a 2D similarity: centre, angle (rad), scale.
Landmarks2D MovedShape(const Eigen::Vector2d& centre, double angle, double scale) {
  Landmarks2D points;
  for (int i = 0; i < kNumLandmarks; ++i)
    points.col(i) = Eigen::Vector2d(30 * std::cos(0.37 * i) + (i % 5), 40 * std::sin(0.23 * i) - (i % 3));
  return (Eigen::Rotation2Dd(angle).toRotationMatrix() * points * scale).colwise() + centre;
}

TEST(LandmarkOneEuroFilter, FollowsASteadilyMovingFaceAndCutsTheShapeJitter) {
  const OutputSmoothingOptions defaults;
  LandmarkOneEuroFilter filter(defaults.landmarks, defaults.face_motion);
  const double dt = 1.0 / 30;
  double steady_error = 0, jitter_in = 0, jitter_out = 0;
  for (int n = 0; n < 120; ++n) {
    // 6 px, 1.5° and 0.5% per frame (a fast head), the shape itself never changes.
    const Landmarks2D truth = MovedShape({200 + 6.0 * n, 240 - 2.0 * n}, Radians(1.5 * n), 1 + 0.005 * n);
    Landmarks2D raw = truth;
    // From frame 60 on, ±1 px of alternating jitter on every point (the tracker's shape noise).
    if (n >= 60)
      for (int i = 0; i < kNumLandmarks; ++i)
        raw.col(i) += Eigen::Vector2d(i % 2 ? 1 : -1, i % 3 ? -1 : 1) * (n % 2 ? 1 : -1);
    const Landmarks2D out = filter.Filter(raw, dt, 60);
    if (n == 0) EXPECT_EQ(out, raw);  // the first sample passes through
    const double error = (out - truth).colwise().norm().mean();
    if (n >= 40 && n < 60) steady_error = std::max(steady_error, error);
    if (n >= 90) {
      jitter_in += (raw - truth).colwise().norm().mean();
      jitter_out += error;
    }
  }
  EXPECT_LT(steady_error, 0.05);  // no lag behind steady motion (px)
  EXPECT_LT(jitter_out, 0.5 * jitter_in);
}

TEST(LandmarkOneEuroFilter, AFaceSpinningPastHalfATurnStaysContinuous) {
  // 10° per frame for 60 frames (600°): the unwrapped angle never jumps by a turn.
  const OutputSmoothingOptions defaults;
  LandmarkOneEuroFilter filter(defaults.landmarks, defaults.face_motion);
  double worst = 0;
  for (int n = 0; n < 60; ++n) {
    const Landmarks2D truth = MovedShape({320, 240}, Radians(10.0 * n), 1.0);
    const Landmarks2D out = filter.Filter(truth, 1.0 / 30, 60);
    if (n >= 10) worst = std::max(worst, (out - truth).colwise().norm().maxCoeff());
  }
  EXPECT_LT(worst, 0.5);
}

TEST(LandmarkOneEuroFilter, RefusesNonFiniteInput) {
  const OutputSmoothingOptions defaults;
  LandmarkOneEuroFilter filter(defaults.landmarks, defaults.face_motion);
  Landmarks2D points = MovedShape({320, 240}, 0, 1);
  points(1, 7) = std::nan("");
  EXPECT_EQ(ErrorMessageOf([&] { filter.Filter(points, 1.0 / 30, 60); }),
            "LandmarkOneEuroFilter: the landmarks are not finite");
  EXPECT_EQ(ErrorMessageOf([&] {
              filter.Filter(MovedShape({320, 240}, 0, 1), 1.0 / 30, 0);
            }),
            "LandmarkOneEuroFilter: eye distance 0 px must be positive");
}

TEST(RotationOneEuroFilter, YawAcrossPlusMinus180StaysContinuous) {
  // Yaw 170° → 190° (= −170°) in 1° steps: every filtered rotation is within 2° of the one
  // before (an Euler filter would swing back through 0°), and it ends near −170°.
  RotationOneEuroFilter filter({.min_cutoff_hz = 1, .beta = 0.5, .derivative_cutoff_hz = 1});
  Eigen::Matrix3d previous;
  for (int n = 0; n <= 80; ++n) {
    const double yaw_deg = std::min(170.0 + n, 190.0);
    const Eigen::Matrix3d raw = RotationFromEuler({Radians(yaw_deg), 0, 0});
    const Eigen::Matrix3d filtered = filter.Filter(raw, 1.0 / 30);
    EXPECT_NEAR((filtered * filtered.transpose() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-9);
    if (n > 0) EXPECT_LT(Degrees(RotationAngleBetween(previous, filtered)), 2.0) << "step " << n;
    // It stays on the short arc between the last sample and 170°.
    EXPECT_LE(Degrees(RotationAngleBetween(filtered, raw)), yaw_deg - 170 + 1e-9);
    previous = filtered;
  }
  EXPECT_LT(Degrees(RotationAngleBetween(previous, RotationFromEuler({Radians(-170.0), 0, 0}))), 0.5);
}

TEST(RotationOneEuroFilter, ConstantRotationPassesAndStepConverges) {
  RotationOneEuroFilter filter({.min_cutoff_hz = 1, .beta = 0, .derivative_cutoff_hz = 1});
  const Eigen::Matrix3d a = RotationFromEuler({0.3, -0.2, 0.1}), b = RotationFromEuler({-0.2, 0.1, 0.4});
  for (int n = 0; n < 10; ++n) EXPECT_LT(RotationAngleBetween(filter.Filter(a, 1.0 / 30), a), 1e-9);
  const double alpha = OneEuroAlpha(1, 1.0 / 30), start = RotationAngleBetween(a, b);
  for (int n = 1; n <= 90; ++n) {
    // Along the geodesic, the remaining angle shrinks by (1 − α) per sample like the scalar filter.
    EXPECT_NEAR(RotationAngleBetween(filter.Filter(b, 1.0 / 30), b), start * std::pow(1 - alpha, n),
                1e-7);  // acos near 0: ~1e-8
  }
}

TEST(OutputSmoother, ConstantResultsPassUnchanged) {
  OutputSmoother smoother;
  for (int n = 1; n <= 30; ++n) {
    const FrameResult raw = Frame(n, 4.0, 0.3, 0.4);
    const FrameResult out = smoother.Apply(raw);
    EXPECT_TRUE(out.motion.flat().isApprox(raw.motion.flat(), 1e-12)) << n;
    EXPECT_TRUE(out.landmarks_px.isApprox(raw.landmarks_px, 1e-12)) << n;
    EXPECT_EQ(out.frame_number, raw.frame_number);
    EXPECT_EQ(out.confidence, raw.confidence);
  }
}

TEST(OutputSmoother, SmoothsEveryChannelAndConvergesAfterAStep) {
  OutputSmoother smoother;
  smoother.Apply(Frame(1, 0, 0.0, 0.0));
  const FrameResult target = Frame(2, 10, 0.8, 0.5);
  FrameResult out = smoother.Apply(target);
  // One frame after the step every channel is between the old value and the new.
  EXPECT_GT(out.motion.expression()[0], 0.0);
  EXPECT_LT(out.motion.expression()[0], 0.8);
  EXPECT_GT(out.motion.rotation()[0], 0.0);
  EXPECT_LT(out.motion.rotation()[0], 0.5);
  EXPECT_GT(out.motion.translation_cm()[0], 0.0);
  EXPECT_LT(out.motion.translation_cm()[0], 10.0);
  EXPECT_GT(out.landmarks_px(0, 0), 300.0);
  EXPECT_LT(out.landmarks_px(0, 0), 310.0);
  EXPECT_GT(out.motion.displacement_px()(0, 0), 0.0);
  EXPECT_LT(out.motion.displacement_px()(0, 0), 10.0);
  for (int n = 3; n <= 150; ++n) out = smoother.Apply(Frame(n, 10, 0.8, 0.5));
  EXPECT_NEAR(out.motion.expression()[0], 0.8, 1e-3);
  EXPECT_NEAR(out.motion.rotation()[0], 0.5, 1e-3);
  EXPECT_NEAR(out.motion.translation_cm()[0], 10, 1e-2);
  EXPECT_NEAR(out.landmarks_px(0, 0), 310, 1e-2);
}

TEST(OutputSmoother, ResetsOnReinitializationAndAfterALostFrame) {
  OutputSmoother smoother;
  for (int n = 1; n <= 10; ++n) smoother.Apply(Frame(n, 0));
  // A re-initialized frame passes through unchanged (a new track; its first value is the start).
  const FrameResult reinit = Frame(11, 25, 0.9, 0.3, ResultOrigin::kInitialized);
  FrameResult out = smoother.Apply(reinit);
  EXPECT_TRUE(out.motion.flat().isApprox(reinit.motion.flat(), 1e-12));
  EXPECT_TRUE(out.landmarks_px.isApprox(reinit.landmarks_px, 1e-12));
  // A lost frame comes back unchanged, and the next tracked frame starts afresh.
  for (int n = 12; n <= 20; ++n) smoother.Apply(Frame(n, 25));
  FrameResult lost;
  lost.frame_number = 21;
  lost.timestamp_ms = 20 * kFrameMs;
  lost.failure_reason = "low confidence";
  out = smoother.Apply(lost);
  EXPECT_FALSE(out.success);
  EXPECT_EQ(out.failure_reason, "low confidence");
  const FrameResult back = Frame(22, -30, 0.1, -0.4);
  out = smoother.Apply(back);
  EXPECT_TRUE(out.motion.flat().isApprox(back.motion.flat(), 1e-12));
}

TEST(OutputSmoother, RefusesTimestampsThatDoNotIncrease) {
  OutputSmoother smoother;
  smoother.Apply(Frame(1, 0));
  smoother.Apply(Frame(2, 0));
  FrameResult same = Frame(3, 0);
  same.timestamp_ms = Frame(2, 0).timestamp_ms;
  EXPECT_EQ(ErrorMessageOf([&] { smoother.Apply(same); }),
            "smoothing: frame 3: timestamp 33.333333333333336 ms is not after the previous frame's (2, "
            "33.333333333333336 ms); timestamps must increase");
  // The explicit timestamp overrides the result's.
  EXPECT_EQ(ErrorMessageOf([&] { smoother.Apply(Frame(3, 0), 1000.0); }), "(no error)");
}

TEST(OutputSmootherOptions, ValidateNamesTheGroupAndParameter) {
  OutputSmoothingOptions options;
  EXPECT_EQ(ErrorMessageOf([&] { options.Validate(); }), "(no error)");
  options.landmarks.min_cutoff_hz = 0;
  EXPECT_EQ(ErrorMessageOf([&] { options.Validate(); }), "smoothing: landmarks min_cutoff 0 Hz is not in (0, 1000]");
  options = {};
  options.rotation.beta = -1;
  EXPECT_EQ(ErrorMessageOf([&] { OutputSmoother smoother(options); }),
            "smoothing: rotation beta -1 is not in [0, 1e+06]");
  options = {};
  options.expression.derivative_cutoff_hz = std::nan("");
  EXPECT_EQ(ErrorMessageOf([&] { options.Validate(); }), "smoothing: expression d_cutoff nan Hz is not in (0, 1000]");
  options = {};
  options.face_motion.beta = 2e6;
  EXPECT_EQ(ErrorMessageOf([&] { options.Validate(); }), "smoothing: face_motion beta 2000000 is not in [0, 1e+06]");
}

TEST(OutputSmootherOptions, JsonNamesEveryGroupAndParameter) {
  const OutputSmoothingOptions defaults;
  const nlohmann::json json = defaults.ToJson();
  EXPECT_EQ(json["filter"], "one-euro");
  for (const SmoothingGroup& group : kSmoothingGroups) {
    const OneEuroParameters& p = defaults.*group.parameters;
    const nlohmann::json& g = json.at(std::string(group.name));
    EXPECT_EQ(g["min_cutoff_hz"], p.min_cutoff_hz) << group.name;
    EXPECT_EQ(g["beta"], p.beta) << group.name;
    EXPECT_EQ(g["d_cutoff_hz"], p.derivative_cutoff_hz) << group.name;
    EXPECT_EQ(g["predict"], p.predict) << group.name;
  }
  EXPECT_EQ(json["face_motion"]["predict"], true);
  EXPECT_EQ(json["landmarks"]["predict"], false);
}

TEST(OutputSmoother, LandmarkSpeedIsInEyeDistances) {
  // The same motion at twice the face size in pixels is smoothed the same, relative to the face.
  OutputSmoothingOptions options;
  options.landmarks.beta = 5;
  OutputSmoother small(options), large(options);
  for (int n = 1; n <= 20; ++n) {
    FrameResult a = Frame(n, 0), b = Frame(n, 0);
    for (int i = 0; i < kNumLandmarks; ++i) {
      a.landmarks_px.col(i) = Eigen::Vector2d((i % 10) * 6.0 + 2.0 * n, i);
      b.landmarks_px.col(i) = 2 * a.landmarks_px.col(i);
    }
    const FrameResult sa = small.Apply(a), sb = large.Apply(b);
    EXPECT_TRUE((2 * sa.landmarks_px).isApprox(sb.landmarks_px, 1e-9)) << n;
  }
}

}  // namespace
}  // namespace gombf
