#include "gombf/tracking/vmc_stream.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>

#include "error_message.h"
#include "gombf/geometry/rotation.h"
#include "gombf/tracking/detail/osc_encoding.h"
#include "udp_test_receiver.h"
#include "arkit_test_names.h"

namespace gombf {
namespace {

using testing::DecodeOscBundle;
using testing::ErrorMessageOf;
using testing::IctIndexInArkitTableOrder;
using testing::IctNamesInArkitTableOrder;
using testing::OscBundleDecoded;
using testing::OscDecoded;
using testing::UdpTestReceiver;
using Bytes = std::vector<uint8_t>;

Bytes BytesOf(std::string_view text) { return Bytes(text.begin(), text.end()); }

FrameResult Frame(double timestamp_ms, bool success = true) {
  FrameResult frame;
  frame.frame_number = 1;
  frame.timestamp_ms = timestamp_ms;
  frame.success = success;
  frame.source = success ? ResultOrigin::kTracked : ResultOrigin::kNone;
  frame.motion = MotionVector(53);
  frame.motion.translation_cm() << 0, 0, 50;
  return frame;
}

// A frontal frame whose values are exact in float: the expected bytes need no rounding.
FrameResult ExactFrame() {
  FrameResult frame = Frame(1500);
  auto delta = frame.motion.expression();
  delta[IctIndexInArkitTableOrder("jawOpen")] = 0.5;
  delta[IctIndexInArkitTableOrder("eyeBlink_L")] = 0.25;
  delta[IctIndexInArkitTableOrder("eyeBlink_R")] = 1.5;   // clamped to 1
  delta[IctIndexInArkitTableOrder("cheekPuff_L")] = 0.5;  // cheekPuff = mean 0.375
  delta[IctIndexInArkitTableOrder("cheekPuff_R")] = 0.25;
  delta[IctIndexInArkitTableOrder("mouthSmile_L")] = -0.25;  // clamped to 0
  return frame;
}

// The test's own OSC writer, from the specification (independent of detail/osc_encoding.cc).
struct ExpectedMessage {
  std::string address;
  std::vector<testing::OscArgument> arguments;
};
void PutPadded(Bytes& out, const std::string& text) {
  out.insert(out.end(), text.begin(), text.end());
  do out.push_back(0);
  while (out.size() % 4 != 0);
}
void PutWord(Bytes& out, uint32_t word) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<uint8_t>(word >> shift));
}
Bytes Expected(const ExpectedMessage& message) {
  Bytes out;
  PutPadded(out, message.address);
  std::string tags = ",";
  for (const auto& argument : message.arguments)
    tags += argument.index() == 0 ? 'i' : argument.index() == 1 ? 'f' : 's';
  PutPadded(out, tags);
  for (const auto& argument : message.arguments) {
    if (argument.index() == 0) PutWord(out, static_cast<uint32_t>(std::get<int32_t>(argument)));
    if (argument.index() == 1) PutWord(out, std::bit_cast<uint32_t>(std::get<float>(argument)));
    if (argument.index() == 2) PutPadded(out, std::get<std::string>(argument));
  }
  return out;
}
Bytes ExpectedBundle(const std::vector<ExpectedMessage>& messages) {
  Bytes out;
  PutPadded(out, "#bundle");
  PutWord(out, 0);
  PutWord(out, 1);
  for (const auto& message : messages) {
    const Bytes bytes = Expected(message);
    PutWord(out, static_cast<uint32_t>(bytes.size()));
    out.insert(out.end(), bytes.begin(), bytes.end());
  }
  return out;
}

std::vector<OscDecoded> DecodeAll(const std::vector<Bytes>& datagrams) {
  std::vector<OscDecoded> messages;
  for (const Bytes& datagram : datagrams) {
    const OscBundleDecoded bundle = DecodeOscBundle(datagram);
    EXPECT_EQ(bundle.time_tag, 1u);
    messages.insert(messages.end(), bundle.messages.begin(), bundle.messages.end());
  }
  return messages;
}

TEST(OscEncoding, OneMessageGoldenBytes) {
  using detail::OscMessage;
  // Address "/VMC/Ext/Blend/Val" (18 bytes + 2 NULs), tags ",sf" + NUL, "JawOpen" + NUL, 0.5f big-endian.
  EXPECT_EQ(OscMessage("/VMC/Ext/Blend/Val").AddString("JawOpen").AddFloat(0.5f).Encode(),
            BytesOf(std::string_view("/VMC/Ext/Blend/Val\0\0,sf\0JawOpen\0\x3f\0\0\0", 36)));
  EXPECT_EQ(OscMessage("/VMC/Ext/OK").AddInt(1).Encode(),
            BytesOf(std::string_view("/VMC/Ext/OK\0,i\0\0\0\0\0\x01", 20)));
  EXPECT_EQ(OscMessage("/VMC/Ext/Blend/Apply").Encode(),
            BytesOf(std::string_view("/VMC/Ext/Blend/Apply\0\0\0\0,\0\0\0", 28)));
  EXPECT_EQ(OscMessage("/a").AddInt(-2).AddString("abcd").Encode(),
            BytesOf(std::string_view("/a\0\0,is\0\xff\xff\xff\xfe"
                                     "abcd\0\0\0\0",
                                     20)));
  EXPECT_EQ(ErrorMessageOf([] { OscMessage("VMC"); }), "OSC address 'VMC' does not start with '/'");
}

TEST(OscEncoding, BundlesKeepTheOrderAndTheLimit) {
  using detail::OscMessage;
  const Bytes ok = OscMessage("/VMC/Ext/OK").AddInt(0).Encode();
  const Bytes time = OscMessage("/VMC/Ext/T").AddFloat(1.5f).Encode();
  const auto one = detail::PackOscBundles({ok, time}, 1500);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0], BytesOf(std::string_view("#bundle\0\0\0\0\0\0\0\0\x01"
                                             "\0\0\0\x14/VMC/Ext/OK\0,i\0\0\0\0\0\0"
                                             "\0\0\0\x14/VMC/Ext/T\0\0,f\0\0\x3f\xc0\0\0",
                                             64)));
  // 100 messages of 8..64 bytes into bundles of at most 200: each full as can be, nothing reordered.
  std::vector<Bytes> messages;
  for (int i = 0; i < 100; ++i) {
    OscMessage message("/m");
    message.AddInt(i);
    for (int k = 0; k < i % 12; ++k) message.AddFloat(static_cast<float>(k));
    messages.push_back(message.Encode());
  }
  const auto bundles = detail::PackOscBundles(messages, 200);
  size_t next = 0;
  for (size_t b = 0; b < bundles.size(); ++b) {
    EXPECT_LE(bundles[b].size(), 200u);
    const OscBundleDecoded decoded = DecodeOscBundle(bundles[b]);
    for (const OscDecoded& message : decoded.messages) EXPECT_EQ(message.IntAt(0), static_cast<int>(next++));
    // Greedy: the next bundle's first message would not have fitted into this one.
    if (b + 1 < bundles.size()) {
      EXPECT_GT(bundles[b].size() + 4 + messages[next].size(), 200u);
    }
  }
  EXPECT_EQ(next, messages.size());
  EXPECT_EQ(ErrorMessageOf([&] { detail::PackOscBundles({messages[11]}, 40); }),
            "OSC message of 68 bytes does not fit into a bundle of at most 40 bytes");
}

TEST(VmcStream, AFrameIsTwoBundlesWithTheExpectedBytes) {
  UdpTestReceiver receiver;
  VmcStream stream({.destination = receiver.destination()}, IctNamesInArkitTableOrder());
  const FrameResult frame = ExactFrame();
  std::vector<ExpectedMessage> expected;
  const auto names = ArkitBlendshapeNames();
  for (int i = 0; i < kArkitBlendshapeCount; ++i) {
    const std::string_view name = names[i];
    const float value = name == "jawOpen"         ? 0.5f
                        : name == "eyeBlinkLeft"  ? 0.25f
                        : name == "eyeBlinkRight" ? 1.0f
                        : name == "cheekPuff"     ? 0.375f
                                                  : 0.0f;
    expected.push_back({"/VMC/Ext/Blend/Val", {PerfectSyncName(name), value}});
  }
  expected.push_back({"/VMC/Ext/Blend/Apply", {}});
  expected.push_back({"/VMC/Ext/Bone/Pos", {std::string("Head"), 0.0f, 0.0f, -0.5f, 0.0f, 0.0f, 0.0f, 1.0f}});
  expected.push_back({"/VMC/Ext/Root/Pos", {std::string("root"), 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 1.0f}});
  expected.push_back({"/VMC/Ext/OK", {int32_t{1}}});
  expected.push_back({"/VMC/Ext/T", {1.5f}});
  // At the default 1472 bytes the first bundle takes the first 31 values (exactly 1472 bytes), the second
  // the other 21, Apply, the head, the root, OK and T (1260 bytes).
  const std::vector<Bytes> golden = {ExpectedBundle({expected.begin(), expected.begin() + 31}),
                                     ExpectedBundle({expected.begin() + 31, expected.end()})};
  EXPECT_EQ(golden[0].size(), 1472u);
  EXPECT_EQ(golden[1].size(), 1260u);
  EXPECT_EQ(stream.EncodeFrame(frame), golden);

  stream.Consume(frame);
  const std::vector<Bytes> received = receiver.ReceiveAll();
  EXPECT_EQ(received, golden);
  EXPECT_EQ(stream.Summary()["tracked_frames"], 1);
  EXPECT_EQ(stream.Summary()["datagrams"], 2);
  EXPECT_EQ(stream.Summary()["largest_datagram_bytes"], 1472);
}

// A moving, expressive head over loopback: all 52 names in order, values in [0, 1], the message order,
// a unit quaternion, and every bundle within the limit (the default and a small one).
TEST(VmcStream, ReceivedFramesAreWellFormed) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> weight(-0.3, 1.3), angle(-0.6, 0.6), offset(-10, 10);
  for (const int limit : {1472, 1500, 256}) {
    UdpTestReceiver receiver;
    VmcStream stream({.destination = receiver.destination(), .max_bundle_bytes = limit}, IctNamesInArkitTableOrder());
    for (int f = 0; f < 20; ++f) {
      FrameResult frame = Frame(40.0 * f);
      for (int e = 0; e < 53; ++e) frame.motion.expression()[e] = weight(rng);
      frame.motion.rotation() << angle(rng), angle(rng), angle(rng);
      frame.motion.translation_cm() << offset(rng), offset(rng), 60 + offset(rng);
      stream.Consume(frame);
      const std::vector<Bytes> datagrams = receiver.ReceiveAll();
      ASSERT_FALSE(datagrams.empty());
      for (const Bytes& datagram : datagrams) {
        EXPECT_LE(datagram.size(), static_cast<size_t>(limit));
        EXPECT_LE(datagram.size(), 1500u);
      }
      if (limit >= 1472) {
        EXPECT_EQ(datagrams.size(), 2u);
      }
      const std::vector<OscDecoded> messages = DecodeAll(datagrams);
      ASSERT_EQ(messages.size(), 57u);
      const auto names = ArkitBlendshapeNames();
      for (int i = 0; i < kArkitBlendshapeCount; ++i) {
        EXPECT_EQ(messages[i].address, "/VMC/Ext/Blend/Val");
        ASSERT_EQ(messages[i].type_tags, "sf");
        EXPECT_EQ(messages[i].StringAt(0), PerfectSyncName(names[i]));
        EXPECT_GE(messages[i].FloatAt(1), 0.0f);
        EXPECT_LE(messages[i].FloatAt(1), 1.0f);
      }
      EXPECT_EQ(messages[52].address, "/VMC/Ext/Blend/Apply");
      EXPECT_EQ(messages[52].type_tags, "");
      EXPECT_EQ(messages[53].address, "/VMC/Ext/Bone/Pos");
      ASSERT_EQ(messages[53].type_tags, "sfffffff");
      EXPECT_EQ(messages[53].StringAt(0), "Head");
      const Eigen::Quaterniond q(messages[53].FloatAt(7), messages[53].FloatAt(4), messages[53].FloatAt(5),
                                 messages[53].FloatAt(6));
      EXPECT_NEAR(q.norm(), 1.0, 1e-6);
      EXPECT_GE(q.w(), 0.0);
      EXPECT_NEAR(messages[53].FloatAt(3), -frame.motion.translation_cm()[2] / 100, 1e-6);
      EXPECT_EQ(messages[54].address, "/VMC/Ext/Root/Pos");
      EXPECT_EQ(messages[54].StringAt(0), "root");
      EXPECT_EQ(messages[55].address, "/VMC/Ext/OK");
      EXPECT_EQ(messages[55].IntAt(0), 1);
      EXPECT_EQ(messages[56].address, "/VMC/Ext/T");
      EXPECT_FLOAT_EQ(messages[56].FloatAt(0), static_cast<float>(0.040 * f));
    }
  }
}

TEST(VmcStream, ALostFrameSendsOnlyOkZeroAndTheTime) {
  UdpTestReceiver receiver;
  VmcStream stream({.destination = receiver.destination()}, IctNamesInArkitTableOrder());
  stream.Consume(ExactFrame());
  ASSERT_EQ(receiver.ReceiveAll().size(), 2u);
  FrameResult lost = ExactFrame();  // values left in a failed frame must not be sent
  lost.success = false;
  lost.source = ResultOrigin::kNone;
  stream.Consume(lost);
  const std::vector<Bytes> received = receiver.ReceiveAll();
  ASSERT_EQ(received.size(), 1u);
  EXPECT_EQ(received[0], ExpectedBundle({{"/VMC/Ext/OK", {int32_t{0}}}, {"/VMC/Ext/T", {1.5f}}}));
  EXPECT_EQ(received[0].size(), 64u);
  // A "successful" frame with non-finite values is lost too.
  FrameResult broken = ExactFrame();
  broken.motion.rotation()[0] = std::nan("");
  EXPECT_EQ(stream.EncodeFrame(broken), std::vector<Bytes>{received[0]});
  EXPECT_EQ(stream.Summary()["lost_frames"], 1);
  EXPECT_EQ(stream.Summary()["tracked_frames"], 1);
}

// The axes of the header comment, checked on head motions a user makes.
TEST(VmcStream, HeadPoseIsInUnityAxesUnmirrored) {
  auto pose_of = [](double yaw_deg, double pitch_deg, double roll_deg, Eigen::Vector3d t_cm = {0, 0, 60}) {
    MotionVector motion(53);
    motion.rotation() << Radians(yaw_deg), Radians(pitch_deg), Radians(roll_deg);
    motion.translation_cm() = t_cm;
    return HeadPoseInUnity(motion);
  };
  const Eigen::Vector3d forward(0, 0, 1), up(0, 1, 0);  // head-local Unity axes: z out of the face, y up
  const UnityPose frontal = pose_of(0, 0, 0, {10, -5, 60});
  EXPECT_NEAR(frontal.rotation.angularDistance(Eigen::Quaterniond::Identity()), 0, 1e-12);
  EXPECT_TRUE(frontal.position_m.isApprox(Eigen::Vector3d(-0.10, 0.05, -0.60)));  // image right = avatar's left
  // Yaw +30°: the nose turns to the image's right, the subject's left; the avatar's left is −x in U.
  EXPECT_LT((pose_of(30, 0, 0).rotation * forward).x(), -0.45);
  // Pitch +20°: chin down.
  EXPECT_LT((pose_of(0, 20, 0).rotation * forward).y(), -0.3);
  // Roll +10°: counter-clockwise in the image; seen from the camera, the image's left is +x in U.
  EXPECT_GT((pose_of(0, 0, 10).rotation * up).x(), 0.15);
  // In general: a model point p (cm) lands where the camera sees it, p_U = −p_cam / 100.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-80, 80), coordinate(-10, 10);
  for (int trial = 0; trial < 50; ++trial) {
    MotionVector motion(53);
    motion.rotation() << Radians(angle(rng)), Radians(angle(rng)), Radians(angle(rng));
    motion.translation_cm() << coordinate(rng), coordinate(rng), 50 + coordinate(rng);
    const UnityPose pose = HeadPoseInUnity(motion);
    EXPECT_NEAR(pose.rotation.norm(), 1.0, 1e-12);
    const Eigen::Vector3d p_model(coordinate(rng), coordinate(rng), coordinate(rng));
    const Eigen::Vector3d p_cam = motion.R_cam_from_model() * p_model + Eigen::Vector3d(motion.translation_cm());
    const Eigen::Vector3d p_head_local(-p_model.x(), p_model.y(), p_model.z());
    EXPECT_TRUE((pose.rotation * (p_head_local / 100) + pose.position_m).isApprox(-p_cam / 100, 1e-12));
  }
}

TEST(VmcStream, DestinationsAreParsedOrRefusedByName) {
  const UdpDestination plain = ParseUdpDestination("127.0.0.1", kVmcDefaultPort, "--vmc");
  EXPECT_EQ(plain.host, "127.0.0.1");
  EXPECT_EQ(plain.port, 39539);
  EXPECT_EQ(ParseUdpDestination("localhost:9000", 1, "--vmc").port, 9000);
  EXPECT_EQ(ParseUdpDestination("[::1]:9000", 1, "--vmc").host, "::1");
  EXPECT_EQ(ParseUdpDestination("[::1]", 7, "--vmc").port, 7);
  EXPECT_EQ(ParseUdpDestination("::1", 7, "--vmc").host, "::1");
  EXPECT_EQ(ParseUdpDestination("[::1]:9000", 1, "--vmc").ToString(), "[::1]:9000");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"", "no host"},
      {":39539", "no host"},
      {"host:", "no port after ':'"},
      {"host:0", "port 0 is not in [1, 65535]"},
      {"host:65536", "port 65536 is not in [1, 65535]"},
      {"host:12ab", "port '12ab' is not a decimal integer"},
      {"host:-5", "port -5 is not in [1, 65535]"},
      {"[::1", "no ']' after the IPv6 address"},
      {"[::1]9000", "only ':PORT' may follow ']'"},
      {"my host", "the host holds a space, '/' or a bracket"},
      {"udp://host", "port '//host' is not a decimal integer"},
  };
  for (const auto& [text, reason] : bad)
    EXPECT_EQ(ErrorMessageOf([&] { ParseUdpDestination(text, 39539, "--vmc"); }),
              fmt::format("--vmc: '{}' is not HOST[:PORT] ({})", text, reason));
  EXPECT_EQ(ErrorMessageOf([] {
              VmcStream stream({.destination = "127.0.0.1", .max_bundle_bytes = 100}, IctNamesInArkitTableOrder());
            }),
            "VMC stream: max_bundle_bytes 100 is not in [256, 65507]");
  const std::string unresolved = ErrorMessageOf(
      [] { VmcStream stream({.destination = "no-such-host.invalid:39539"}, IctNamesInArkitTableOrder()); });
  EXPECT_EQ(unresolved.rfind("--vmc: cannot resolve host 'no-such-host.invalid' (", 0), 0u) << unresolved;
  CheckUdpDestinationResolves(plain, "--vmc");
  // A model with other expression names is refused before anything is sent.
  EXPECT_EQ(
      ErrorMessageOf([] { VmcStream stream({.destination = "127.0.0.1"}, {"smile"}); })
          .rfind("--vmc: the face model's expressions cannot be streamed as ARKit blendshapes: ARKit blendshape map: "
                 "the model's 1 expression names do not match the ICT/ARKit table (missing: eyeBlink_L, ",
                 0),
      0u);
}

TEST(VmcStream, NothingListeningIsNotAnError) {
  int port = 0;
  {
    UdpTestReceiver closed;  // a port that was free a moment ago, now closed
    port = closed.port();
  }
  VmcStream stream({.destination = fmt::format("127.0.0.1:{}", port)}, IctNamesInArkitTableOrder());
  for (int f = 0; f < 5; ++f) stream.Consume(ExactFrame());
  EXPECT_EQ(stream.Summary()["send_errors"], 0);
  EXPECT_EQ(stream.Summary()["datagrams"], 10);
}

}  // namespace
}  // namespace gombf
