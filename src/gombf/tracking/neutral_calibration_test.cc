#include "gombf/tracking/neutral_calibration.h"

#include <gtest/gtest.h>

#include <fstream>

#include "error_message.h"
#include "test_support.h"

namespace gombf {
namespace {

using testing::ErrorMessageOf;

const std::vector<std::string> kNames = {"jawOpen", "mouthSmileLeft", "browInnerUp"};

FrameResult WithExpression(int64_t number, const Eigen::Vector3d& weights, bool success = true) {
  FrameResult r;
  r.frame_number = number;
  r.success = success;
  r.source = success ? ResultOrigin::kTracked : ResultOrigin::kNone;
  r.motion = MotionVector(3);
  r.motion.expression() = weights;
  return r;
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

TEST(NeutralCalibration, RelativeWeightsStillReachOne) {
  const Eigen::Vector3d neutral(0.2, 0.0, 0.5);
  const Eigen::Vector3d w = ExpressionRelativeToNeutral(Eigen::Vector3d(0.6, 0.3, 1.2), neutral);
  EXPECT_NEAR(w[0], 0.5, 1e-12);  // (0.6 − 0.2) / 0.8
  EXPECT_NEAR(w[1], 0.3, 1e-12);  // a zero rest weight: unchanged
  EXPECT_NEAR(w[2], 1.0, 1e-12);  // clamped
  EXPECT_EQ(ExpressionRelativeToNeutral(Eigen::Vector3d(1, 1, 1), neutral), Eigen::Vector3d(1, 1, 1));
  EXPECT_EQ(ExpressionRelativeToNeutral(neutral, neutral), Eigen::Vector3d::Zero());
  EXPECT_EQ(ExpressionRelativeToNeutral(Eigen::Vector3d(0.1, -0.2, 0.4), neutral), Eigen::Vector3d::Zero());
}

TEST(NeutralCalibration, RecordsTheMeanOverTheFirstFramesWithAFace) {
  NeutralCalibration calibration(kNames, 2);
  EXPECT_TRUE(calibration.recording());
  // A frame without a face is passed through and not recorded.
  EXPECT_FALSE(calibration.Apply(WithExpression(1, {0.9, 0.9, 0.9}, false)).success);
  FrameResult out = calibration.Apply(WithExpression(2, {0.1, 0.2, 0.3}));
  EXPECT_EQ(out.motion.expression(), Eigen::Vector3d::Zero());  // relative to itself
  out = calibration.Apply(WithExpression(3, {0.3, 0.0, 0.3}));
  EXPECT_FALSE(calibration.recording());
  const NeutralFace neutral = calibration.neutral();
  EXPECT_EQ(neutral.frames, 2);
  EXPECT_TRUE(neutral.weights.isApprox(Eigen::Vector3d(0.2, 0.1, 0.3)));
  // Frozen from now on.
  out = calibration.Apply(WithExpression(4, {0.6, 1.0, 0.3}));
  EXPECT_TRUE(out.motion.expression().isApprox(Eigen::Vector3d(0.5, 1.0, 0.0)));
  EXPECT_TRUE(calibration.neutral().weights.isApprox(Eigen::Vector3d(0.2, 0.1, 0.3)));
}

TEST(NeutralCalibration, RestWeightsAreClampedSoTheRescalingStaysFinite) {
  NeutralCalibration calibration(kNames, 1);
  calibration.Apply(WithExpression(1, {1.3, -0.2, 0.5}));
  EXPECT_TRUE(calibration.neutral().weights.isApprox(Eigen::Vector3d(kMaxNeutralWeight, 0.0, 0.5)));
}

TEST(NeutralCalibration, FileRoundTrip) {
  const auto dir = testing::ScratchDir("neutral_round_trip");
  const NeutralFace face{.expression_names = kNames, .weights = Eigen::Vector3d(0.125, 0.0, 0.9), .frames = 30};
  WriteNeutralFaceFile(dir / "me.json", face);
  const NeutralFace back = ReadNeutralFaceFile(dir / "me.json");
  EXPECT_EQ(back.expression_names, kNames);
  EXPECT_EQ(back.weights, face.weights);  // bit for bit (JSON keeps doubles exactly)
  EXPECT_EQ(back.frames, 30);
  NeutralCalibration calibration(back);
  EXPECT_FALSE(calibration.recording());
  EXPECT_TRUE(calibration.Apply(WithExpression(1, {0.125, 0.5, 0.95}))
                  .motion.expression()
                  .isApprox(Eigen::Vector3d(0.0, 0.5, 0.5)));
  EXPECT_EQ(ErrorMessageOf([&] { back.CheckNames(kNames, "me.json"); }), "(no error)");
  EXPECT_EQ(ErrorMessageOf([&] {
              back.CheckNames({"jawOpen", "mouthSmileRight", "browInnerUp"}, "me.json");
            }),
            "me.json: expression 1 is 'mouthSmileLeft' in the rest face but 'mouthSmileRight' in the model (recorded "
            "with another model?)");
  EXPECT_EQ(ErrorMessageOf([&] { back.CheckNames({"jawOpen"}, "me.json"); }),
            "me.json: the rest face has 3 expressions, the model 1 (recorded with another model?)");
}

TEST(NeutralCalibration, BadFilesAreNamedWithTheField) {
  const auto dir = testing::ScratchDir("neutral_bad_files");
  const std::string good_names = R"("expression_names": ["jawOpen", "mouthSmileLeft", "browInnerUp"])";
  struct Case {
    std::string text, message;
  };
  const std::string f = (dir / "bad.json").string();
  const std::vector<Case> cases = {
      {"{", f + ": not JSON ("},
      {"[1, 2]", f + ": not a neutral face file (a JSON object with \"format\": \"gombf-neutral-face\")"},
      {R"({"format": "gombf-tracker", "version": 1})",
       f + ": \"format\" must be \"gombf-neutral-face\" (not a neutral face file)"},
      {R"({"format": "gombf-neutral-face"})", f + ": \"version\" is missing or not an integer"},
      {R"({"format": "gombf-neutral-face", "version": 2})",
       f + ": version 2 is not supported (this gombf reads version 1)"},
      {R"({"format": "gombf-neutral-face", "version": 1, "frames": 0})",
       f + ": \"frames\" = 0 is not in [1, 1000000000]"},
      {R"({"format": "gombf-neutral-face", "version": 1, "frames": 2.5})",
       f + ": \"frames\" is missing or not an integer"},
      {R"({"format": "gombf-neutral-face", "version": 1, "frames": 3, "neutral": [0, 0, 0]})",
       f + ": \"expression_names\" is missing or not an array"},
      {R"({"format": "gombf-neutral-face", "version": 1, "frames": 3, )" + good_names + "}",
       f + ": \"neutral\" is missing or not an array"},
      {R"({"format": "gombf-neutral-face", "version": 1, "frames": 3, )" + good_names + R"(, "neutral": [0, 0]})",
       f + ": 2 neutral weights for 3 expression names"},
      {R"({"format": "gombf-neutral-face", "version": 1, "frames": 3, )" + good_names + R"(, "neutral": [0, "a", 0]})",
       f + ": neutral[1] is not a number"},
      {R"({"format": "gombf-neutral-face", "version": 1, "frames": 3, )" + good_names + R"(, "neutral": [0, 0.99, 0]})",
       f + ": neutral[1] (mouthSmileLeft) = 0.99 is not in [0, 0.95]"},
      {R"({"format": "gombf-neutral-face", "version": 1, "frames": 3, )" + good_names + R"(, "neutral": [-0.1, 0, 0]})",
       f + ": neutral[0] (jawOpen) = -0.1 is not in [0, 0.95]"},
      {R"({"format": "gombf-neutral-face", "version": 1, "frames": 3, "expression_names": ["a", 7], "neutral": [0, 0]})",
       f + ": expression_names[1] is not a string"},
      {R"({"format": "gombf-neutral-face", "version": 1, "frames": 3, "expression_names": ["a", "a"], "neutral": [0, 0]})",
       f + ": expression name 'a' appears twice"},
      {R"({"format": "gombf-neutral-face", "version": 1, "frames": 3, "expression_names": [], "neutral": []})",
       f + ": no expression names"},
  };
  for (const Case& c : cases) {
    WriteText(dir / "bad.json", c.text);
    const std::string message = ErrorMessageOf([&] { ReadNeutralFaceFile(dir / "bad.json"); });
    EXPECT_EQ(message.substr(0, c.message.size()), c.message) << c.text;
  }
  EXPECT_EQ(ErrorMessageOf([&] { ReadNeutralFaceFile(dir / "missing.json"); }),
            (dir / "missing.json").string() + ": neutral face file does not exist");
  std::filesystem::create_directories(dir / "folder.json");
  EXPECT_EQ(ErrorMessageOf([&] { ReadNeutralFaceFile(dir / "folder.json"); }),
            (dir / "folder.json").string() + ": neutral face file is a directory, not a file");
}

TEST(NeutralCalibration, RefusesBadArguments) {
  EXPECT_EQ(ErrorMessageOf([] { NeutralCalibration(kNames, 0); }),
            "neutral calibration: frames to record must be at least 1, got 0");
  NeutralCalibration calibration(kNames, 3);
  FrameResult two = WithExpression(1, {0, 0, 0});
  two.motion = MotionVector(2);
  EXPECT_EQ(ErrorMessageOf([&] { calibration.Apply(two); }),
            "neutral calibration: frame 1 has 2 expressions, the rest face 3");
}

}  // namespace
}  // namespace gombf
