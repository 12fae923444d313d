#include "gombf/model/arkit_blendshapes.h"

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "error_message.h"
#include "model_fixture.h"

namespace gombf {
namespace {

// ICT-FaceKit's 53 expression names in its basis order (the tracking.csv header's order).
std::vector<std::string> IctExpressionNames() {
  return {
      "browDown_L",       "browDown_R",      "browInnerUp_L",   "browInnerUp_R", "browOuterUp_L", "browOuterUp_R",
      "cheekPuff_L",      "cheekPuff_R",     "cheekSquint_L",   "cheekSquint_R", "eyeBlink_L",    "eyeBlink_R",
      "eyeLookDown_L",    "eyeLookDown_R",   "eyeLookIn_L",     "eyeLookIn_R",   "eyeLookOut_L",  "eyeLookOut_R",
      "eyeLookUp_L",      "eyeLookUp_R",     "eyeSquint_L",     "eyeSquint_R",   "eyeWide_L",     "eyeWide_R",
      "jawForward",       "jawLeft",         "jawOpen",         "jawRight",      "mouthClose",    "mouthDimple_L",
      "mouthDimple_R",    "mouthFrown_L",    "mouthFrown_R",    "mouthFunnel",   "mouthLeft",     "mouthLowerDown_L",
      "mouthLowerDown_R", "mouthPress_L",    "mouthPress_R",    "mouthPucker",   "mouthRight",    "mouthRollLower",
      "mouthRollUpper",   "mouthShrugLower", "mouthShrugUpper", "mouthSmile_L",  "mouthSmile_R",  "mouthStretch_L",
      "mouthStretch_R",   "mouthUpperUp_L",  "mouthUpperUp_R",  "noseSneer_L",   "noseSneer_R"};
}

int IndexOf(const std::vector<std::string>& names, const std::string& name) {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

TEST(ArkitBlendshapes, FiftyTwoUniqueCamelCaseNamesInAppleOrder) {
  const auto names = ArkitBlendshapeNames();
  ASSERT_EQ(names.size(), 52u);
  ASSERT_EQ(kArkitBlendshapeCount, 52);
  std::set<std::string_view> unique(names.begin(), names.end());
  EXPECT_EQ(unique.size(), 52u);
  for (const std::string_view name : names) {
    EXPECT_TRUE(std::islower(static_cast<unsigned char>(name[0]))) << name;
    EXPECT_EQ(name.find('_'), std::string_view::npos) << name;
  }
  // Apple's grouping: left eye first, the tongue last.
  EXPECT_EQ(names[0], "eyeBlinkLeft");
  EXPECT_EQ(names[7], "eyeBlinkRight");
  EXPECT_EQ(names[14], "jawForward");
  EXPECT_EQ(names[17], "jawOpen");
  EXPECT_EQ(names[41], "browDownLeft");
  EXPECT_EQ(names[43], "browInnerUp");
  EXPECT_EQ(names[46], "cheekPuff");
  EXPECT_EQ(names[49], "noseSneerLeft");
  EXPECT_EQ(names[51], "tongueOut");
  EXPECT_EQ(ArkitBlendshapeIndex("mouthSmileRight"), 24);
  EXPECT_EQ(ArkitBlendshapeIndex("MouthSmileRight"), -1);
}

TEST(ArkitBlendshapes, PerfectSyncNamesArePascalCase) {
  EXPECT_EQ(PerfectSyncName("jawOpen"), "JawOpen");
  EXPECT_EQ(PerfectSyncName("eyeBlinkLeft"), "EyeBlinkLeft");
  EXPECT_EQ(PerfectSyncName("mouthSmileRight"), "MouthSmileRight");
  EXPECT_EQ(PerfectSyncName("tongueOut"), "TongueOut");
  EXPECT_EQ(testing::ErrorMessageOf([] { PerfectSyncName("jaw_open"); }),
            "PerfectSyncName: 'jaw_open' is not one of the 52 ARKit blendshape names");
}

TEST(ArkitBlendshapes, TableUsesEveryIctNameOnceAndOnlyTongueOutHasNoSource) {
  std::multiset<std::string_view> used;
  for (const ArkitSource& row : ArkitSourceTable()) {
    for (int k = 0; k < row.count; ++k) used.insert(row.model_names[k]);
    if (row.count == 0) EXPECT_EQ(row.arkit_name, "tongueOut");
  }
  EXPECT_EQ(used.size(), 53u);
  for (const std::string& name : IctExpressionNames()) EXPECT_EQ(used.count(name), 1u) << name;
}

TEST(ArkitBlendshapes, MapsOneToOnePairsToTheirMeanAndClamps) {
  const std::vector<std::string> ict = IctExpressionNames();
  const ArkitBlendshapeMap map(ict);
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(53);
  delta[IndexOf(ict, "jawOpen")] = 0.4;
  delta[IndexOf(ict, "eyeBlink_L")] = 0.9;
  delta[IndexOf(ict, "eyeBlink_R")] = 0.1;
  delta[IndexOf(ict, "cheekPuff_L")] = 0.6;
  delta[IndexOf(ict, "cheekPuff_R")] = 0.2;
  delta[IndexOf(ict, "browInnerUp_L")] = 1.4;  // the regressed δ is not clamped; the mean is, after
  delta[IndexOf(ict, "browInnerUp_R")] = 0.2;
  delta[IndexOf(ict, "mouthSmile_R")] = 1.7;
  delta[IndexOf(ict, "mouthFrown_L")] = -0.3;
  delta[IndexOf(ict, "noseSneer_L")] = std::numeric_limits<double>::quiet_NaN();
  const auto values = map.Map(delta);
  auto value = [&](std::string_view name) { return values[ArkitBlendshapeIndex(name)]; };
  EXPECT_FLOAT_EQ(value("jawOpen"), 0.4f);
  EXPECT_FLOAT_EQ(value("eyeBlinkLeft"), 0.9f);
  EXPECT_FLOAT_EQ(value("eyeBlinkRight"), 0.1f);
  EXPECT_FLOAT_EQ(value("cheekPuff"), 0.4f);
  EXPECT_FLOAT_EQ(value("browInnerUp"), 0.8f);
  EXPECT_FLOAT_EQ(value("mouthSmileRight"), 1.0f);
  EXPECT_FLOAT_EQ(value("mouthFrownLeft"), 0.0f);
  EXPECT_FLOAT_EQ(value("noseSneerLeft"), 0.0f);
  EXPECT_FLOAT_EQ(value("tongueOut"), 0.0f);
  for (const float v : values) {
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
  }
  // Basis order does not matter: a shuffled list maps by name.
  std::vector<std::string> reversed(ict.rbegin(), ict.rend());
  const ArkitBlendshapeMap reversed_map(reversed);
  EXPECT_EQ(reversed_map.Map(delta.reverse()), values);
}

TEST(ArkitBlendshapes, RefusesOtherNamesAndWrongSizesNamingThem) {
  std::vector<std::string> names = IctExpressionNames();
  names[IndexOf(names, "jawOpen")] = "mouthOpen";
  EXPECT_EQ(testing::ErrorMessageOf([&] { ArkitBlendshapeMap map(names); }),
            "ARKit blendshape map: the model's 53 expression names do not match the ICT/ARKit table (missing: "
            "jawOpen; not an ARKit source: mouthOpen)");
  names = IctExpressionNames();
  names.pop_back();
  EXPECT_EQ(testing::ErrorMessageOf([&] { ArkitBlendshapeMap map(names); }),
            "ARKit blendshape map: the model's 52 expression names do not match the ICT/ARKit table (missing: "
            "noseSneer_R)");
  const ArkitBlendshapeMap map(IctExpressionNames());
  EXPECT_EQ(testing::ErrorMessageOf([&] { map.Map(Eigen::VectorXd::Zero(52)); }),
            "ARKit blendshape map: 52 expression weights given, the model has 53");
}

// The side convention the header states, checked on the model itself: +x is the subject's left, every
// `_L` shape moves the +x side, jawLeft/mouthLeft move toward +x.
TEST(ArkitBlendshapes, IctLeftShapesMoveTheSubjectsLeftSide) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  EXPECT_EQ(model.expression_names, IctExpressionNames());
  ArkitBlendshapeMap map(model.expression_names);  // the real model's names are accepted
  // iBUG points 37 and 46 (indices 36, 45) are the outer corners of the subject's right and left eye.
  EXPECT_LT(model.neutral_vertices(0, model.landmark_vertex_ids[36]), -2.0f);
  EXPECT_GT(model.neutral_vertices(0, model.landmark_vertex_ids[45]), 2.0f);
  const int v = model.num_vertices();
  // Displacement-weighted mean x of where an expression moves the mesh, and its mean x displacement.
  auto moved = [&](const std::string& name) {
    const int e = model.ExpressionIndex(name);
    EXPECT_GE(e, 0) << name;
    double weight_sum = 0, weighted_x = 0, dx_sum = 0;
    for (int i = 0; i < v; ++i) {
      const Eigen::Vector3f d = model.expression_basis.col(e).segment<3>(3 * i);
      const double w = d.norm();
      weight_sum += w;
      weighted_x += w * model.neutral_vertices(0, i);
      dx_sum += w * d.x();
    }
    return std::pair<double, double>{weighted_x / weight_sum, dx_sum / weight_sum};
  };
  int left_shapes = 0;
  for (const std::string& name : model.expression_names) {
    if (name.size() < 2 || name.substr(name.size() - 2) != "_L") continue;
    ++left_shapes;
    const std::string right = name.substr(0, name.size() - 2) + "_R";
    const double left_x = moved(name).first;
    const double right_x = moved(right).first;
    EXPECT_GT(left_x, 1.0) << name << " moves the mesh at mean x " << left_x << " cm";
    EXPECT_LT(right_x, -1.0) << right << " moves the mesh at mean x " << right_x << " cm";
  }
  EXPECT_EQ(left_shapes, 20);
  EXPECT_GT(moved("jawLeft").second, 0.0);
  EXPECT_LT(moved("jawRight").second, 0.0);
  EXPECT_GT(moved("mouthLeft").second, 0.0);
  EXPECT_LT(moved("mouthRight").second, 0.0);
}

}  // namespace
}  // namespace gombf
