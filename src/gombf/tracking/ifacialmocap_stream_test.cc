#include "gombf/tracking/ifacialmocap_stream.h"

#include <gtest/gtest.h>

#include <map>
#include <set>
#include <sstream>

#include "error_message.h"
#include "gombf/geometry/rotation.h"
#include "udp_test_receiver.h"
#include "arkit_test_names.h"

namespace gombf {
namespace {

using testing::ErrorMessageOf;
using testing::IctIndexInArkitTableOrder;
using testing::IctNamesInArkitTableOrder;
using testing::UdpTestReceiver;

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::stringstream stream(text);
  for (std::string part; std::getline(stream, part, separator);) parts.push_back(part);
  return parts;
}

FrameResult TrackedFrame() {
  FrameResult frame;
  frame.success = true;
  frame.source = ResultOrigin::kTracked;
  frame.timestamp_ms = 80;
  frame.motion = MotionVector(53);
  frame.motion.expression()[IctIndexInArkitTableOrder("jawOpen")] = 0.424;      // 42
  frame.motion.expression()[IctIndexInArkitTableOrder("eyeBlink_L")] = 0.996;   // 100
  frame.motion.expression()[IctIndexInArkitTableOrder("mouthSmile_R")] = 1.4;   // clamped: 100
  frame.motion.expression()[IctIndexInArkitTableOrder("mouthFrown_L")] = -0.2;  // clamped: 0
  frame.motion.expression()[IctIndexInArkitTableOrder("browInnerUp_L")] = 0.3;  // browInnerUp = mean: 20
  frame.motion.expression()[IctIndexInArkitTableOrder("browInnerUp_R")] = 0.1;
  frame.motion.rotation() << Radians(10), Radians(-5), Radians(2);  // yaw, pitch, roll
  frame.motion.translation_cm() << 1, -2, 55;
  return frame;
}

// The 52 names of the iPhone app's own example datagram (ifacialmocap.com, "for developer").
const std::set<std::string> kAppNames = {
    "mouthSmile_R",   "eyeLookOut_L",     "mouthUpperUp_L", "eyeWide_R",       "mouthClose",     "mouthPucker",
    "mouthRollLower", "eyeBlink_R",       "eyeLookDown_L",  "cheekSquint_R",   "eyeBlink_L",     "tongueOut",
    "jawRight",       "eyeLookIn_R",      "cheekSquint_L",  "mouthDimple_L",   "mouthPress_L",   "eyeSquint_L",
    "mouthRight",     "mouthShrugLower",  "eyeLookUp_R",    "eyeLookOut_R",    "mouthPress_R",   "cheekPuff",
    "jawForward",     "mouthLowerDown_L", "mouthFrown_L",   "mouthShrugUpper", "browOuterUp_L",  "browInnerUp",
    "mouthDimple_R",  "browDown_R",       "mouthUpperUp_R", "mouthRollUpper",  "mouthFunnel",    "mouthStretch_R",
    "mouthFrown_R",   "eyeLookDown_R",    "jawOpen",        "jawLeft",         "browDown_L",     "mouthSmile_L",
    "noseSneer_R",    "mouthLowerDown_R", "noseSneer_L",    "eyeWide_L",       "mouthStretch_L", "browOuterUp_R",
    "eyeLookIn_L",    "eyeSquint_R",      "eyeLookUp_L",    "mouthLeft"};

TEST(IFacialMocapStream, NamesAreTheAppsNames) {
  EXPECT_EQ(IFacialMocapName("eyeBlinkLeft"), "eyeBlink_L");
  EXPECT_EQ(IFacialMocapName("mouthSmileRight"), "mouthSmile_R");
  EXPECT_EQ(IFacialMocapName("jawLeft"), "jawLeft");
  EXPECT_EQ(IFacialMocapName("mouthRight"), "mouthRight");
  EXPECT_EQ(IFacialMocapName("browInnerUp"), "browInnerUp");
  EXPECT_EQ(IFacialMocapName("tongueOut"), "tongueOut");
  std::set<std::string> ours;
  for (const std::string_view name : ArkitBlendshapeNames()) ours.insert(IFacialMocapName(name));
  EXPECT_EQ(kAppNames.size(), 52u);
  EXPECT_EQ(ours, kAppNames);
  EXPECT_EQ(ErrorMessageOf([] { IFacialMocapName("eyeBlink_L"); }),
            "IFacialMocapName: 'eyeBlink_L' is not one of the 52 ARKit blendshape names");
}

TEST(IFacialMocapStream, TheDatagramHasTheAppsFormat) {
  UdpTestReceiver receiver;
  IFacialMocapStream stream({.destination = receiver.destination()}, IctNamesInArkitTableOrder());
  const std::string text = stream.EncodeFrame(TrackedFrame());
  // The head: pitch −5°, yaw 10°, roll 2°; position (1, −2, 55) cm in camera axes → (0.01, 0.02, −0.55) m.
  const std::string tail = "=head#-5.0000,10.0000,2.0000,0.01000,0.02000,-0.55000|rightEye#0,0,0|leftEye#0,0,0|";
  ASSERT_GE(text.size(), tail.size());
  EXPECT_EQ(text.substr(text.size() - tail.size()), tail);
  EXPECT_EQ(text.rfind("eyeBlink_L-100|eyeLookDownLeft", 0), std::string::npos);  // camelCase never leaks
  EXPECT_EQ(text.rfind("eyeBlink_L-100|eyeLookDown_L-0|", 0), 0u);
  // Parsed the way receivers parse it: one '=' between the blendshapes and the bones.
  const std::vector<std::string> halves = Split(text, '=');
  ASSERT_EQ(halves.size(), 2u);
  const std::vector<std::string> items = Split(halves[0], '|');
  ASSERT_EQ(items.size(), 52u);
  std::map<std::string, int> values;
  const auto arkit = ArkitBlendshapeNames();
  for (size_t i = 0; i < items.size(); ++i) {
    const std::vector<std::string> pair = Split(items[i], '-');
    ASSERT_EQ(pair.size(), 2u) << items[i];
    EXPECT_EQ(pair[0], IFacialMocapName(arkit[i]));
    const int value = std::stoi(pair[1]);
    EXPECT_EQ(std::to_string(value), pair[1]);
    EXPECT_GE(value, 0);
    EXPECT_LE(value, 100);
    values[pair[0]] = value;
  }
  EXPECT_EQ(values["jawOpen"], 42);
  EXPECT_EQ(values["eyeBlink_L"], 100);
  EXPECT_EQ(values["mouthSmile_R"], 100);
  EXPECT_EQ(values["mouthFrown_L"], 0);
  EXPECT_EQ(values["browInnerUp"], 20);
  EXPECT_EQ(values["tongueOut"], 0);
  const std::vector<std::string> bones = Split(halves[1], '|');
  ASSERT_EQ(bones.size(), 3u);
  EXPECT_EQ(Split(bones[0], '#')[0], "head");
  EXPECT_EQ(Split(Split(bones[0], '#')[1], ',').size(), 6u);
  EXPECT_EQ(bones[1], "rightEye#0,0,0");
  EXPECT_EQ(bones[2], "leftEye#0,0,0");

  // Over loopback: one datagram per tracked frame, nothing for a lost one.
  stream.Consume(TrackedFrame());
  FrameResult lost = TrackedFrame();
  lost.success = false;
  stream.Consume(lost);
  FrameResult second = TrackedFrame();
  second.motion.expression()[IctIndexInArkitTableOrder("jawOpen")] = 0.05;
  stream.Consume(second);
  const auto received = receiver.ReceiveAll();
  ASSERT_EQ(received.size(), 2u);
  EXPECT_EQ(std::string(received[0].begin(), received[0].end()), text);
  EXPECT_NE(std::string(received[1].begin(), received[1].end()).find("|jawOpen-5|"), std::string::npos);
  EXPECT_LT(received[0].size(), 1500u);
  EXPECT_EQ(stream.EncodeFrame(lost), "");
  EXPECT_EQ(stream.Summary()["tracked_frames"], 2);
  EXPECT_EQ(stream.Summary()["lost_frames_not_sent"], 1);
}

TEST(IFacialMocapStream, BadDestinationsAreNamed) {
  EXPECT_EQ(ParseUdpDestination("10.0.0.2", kIFacialMocapDefaultPort, "--ifacialmocap").port, 49983);
  EXPECT_EQ(
      ErrorMessageOf([] { IFacialMocapStream stream({.destination = "10.0.0.2:70000"}, IctNamesInArkitTableOrder()); }),
      "--ifacialmocap: '10.0.0.2:70000' is not HOST[:PORT] (port 70000 is not in [1, 65535])");
}

}  // namespace
}  // namespace gombf
