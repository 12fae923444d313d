#include "gombf/tracking/vmc_stream.h"

#include <cmath>

#include "gombf/core/error.h"
#include "gombf/tracking/detail/osc_encoding.h"
#include "gombf/tracking/detail/udp_sender.h"

namespace gombf {
namespace {

constexpr int kMinBundleBytes = 256;    // room for the largest message (Bone/Pos, 68 bytes) with margin
constexpr int kMaxBundleBytes = 65507;  // the largest UDP payload over IPv4

// The float sent for a value: −0 becomes +0 (x + 0 is +0 for x = −0), so a frontal pose always sends
// the same bytes whatever sign the arithmetic left on a zero.
float Wire(double value) { return static_cast<float>(value) + 0.0f; }

}  // namespace

void VmcStreamOptions::Validate() const {
  Destination();
  GOMBF_CHECK(max_bundle_bytes >= kMinBundleBytes && max_bundle_bytes <= kMaxBundleBytes,
              "VMC stream: max_bundle_bytes {} is not in [{}, {}]", max_bundle_bytes, kMinBundleBytes, kMaxBundleBytes);
}

UdpDestination VmcStreamOptions::Destination() const {
  return ParseUdpDestination(destination, kVmcDefaultPort, "--vmc");
}

UnityPose HeadPoseInUnity(const MotionVector& motion) {
  // S = diag(−1, 1, 1) takes model axes (x = subject's left) to the head's Unity axes (x = its right); the
  // camera → U change is −I. R_U = −R_cam_from_model·S (see the header).
  Eigen::Matrix3d rotation = -motion.R_cam_from_model();
  rotation.col(0) = -rotation.col(0);
  UnityPose pose;
  pose.position_m = -Eigen::Vector3d(motion.translation_cm()) / 100.0;
  pose.rotation = Eigen::Quaterniond(rotation).normalized();
  if (pose.rotation.w() < 0) pose.rotation.coeffs() = -pose.rotation.coeffs();  // one of the two signs, always
  return pose;
}

VmcStream::VmcStream(const VmcStreamOptions& options, const std::vector<std::string>& model_expression_names)
    : BlendshapeUdpStream(model_expression_names, "--vmc", PerfectSyncName, detail::Validated(options).Destination()),
      options_(options) {}

VmcStream::~VmcStream() = default;

std::vector<std::vector<uint8_t>> VmcStream::EncodeFrame(const FrameResult& result) const {
  using detail::OscMessage;
  std::vector<std::vector<uint8_t>> messages;
  const bool tracked = result.success && result.motion.AllFinite();
  if (tracked) {
    const std::array<float, kArkitBlendshapeCount> values = blendshape_map().Map(result.motion.expression());
    for (int i = 0; i < kArkitBlendshapeCount; ++i)
      messages.push_back(OscMessage("/VMC/Ext/Blend/Val").AddString(wire_name(i)).AddFloat(Wire(values[i])).Encode());
    messages.push_back(OscMessage("/VMC/Ext/Blend/Apply").Encode());
    const UnityPose head = HeadPoseInUnity(result.motion);
    OscMessage bone("/VMC/Ext/Bone/Pos");
    bone.AddString("Head");
    for (int k = 0; k < 3; ++k) bone.AddFloat(Wire(head.position_m[k]));
    bone.AddFloat(Wire(head.rotation.x()))
        .AddFloat(Wire(head.rotation.y()))
        .AddFloat(Wire(head.rotation.z()))
        .AddFloat(Wire(head.rotation.w()));
    messages.push_back(bone.Encode());
    messages.push_back(OscMessage("/VMC/Ext/Root/Pos")
                           .AddString("root")
                           .AddFloat(0)
                           .AddFloat(0)
                           .AddFloat(0)
                           .AddFloat(0)
                           .AddFloat(0)
                           .AddFloat(0)
                           .AddFloat(1)
                           .Encode());
  }
  messages.push_back(OscMessage("/VMC/Ext/OK").AddInt(tracked ? 1 : 0).Encode());
  messages.push_back(OscMessage("/VMC/Ext/T").AddFloat(Wire(result.timestamp_ms / 1000.0)).Encode());
  return detail::PackOscBundles(messages, static_cast<size_t>(options_.max_bundle_bytes));
}

void VmcStream::Consume(const FrameResult& result) {
  for (const std::vector<uint8_t>& bundle : EncodeFrame(result)) sender().Send(bundle);
  (result.success && result.motion.AllFinite() ? tracked_frames_ : lost_frames_) += 1;
}

nlohmann::json VmcStream::Summary() const { return CountsSummary("vmc", "lost_frames"); }

}  // namespace gombf
