// `gombf track --vmc HOST[:PORT]`: every frame as VMC protocol messages (protocol.vmc.info, the
// "Marionette" side: VSeeFace, VMagicMirror, Warudo, VNyan, EVMC4U in Unity, VMC4B in Blender), OSC 1.0
// over UDP.
//
// A tracked frame is, in this order:
//   /VMC/Ext/Blend/Val (s name, f value)   × 52: the ARKit blendshapes (model/arkit_blendshapes.h) under
//                                          their Perfect Sync names (JawOpen, EyeBlinkLeft, ...), in [0, 1]
//   /VMC/Ext/Blend/Apply                   the receiver applies the values above
//   /VMC/Ext/Bone/Pos (s "Head", f px py pz qx qy qz qw)   head position (m) and rotation (unit quaternion)
//   /VMC/Ext/Root/Pos (s "root", f 0 0 0 0 0 0 1)           the avatar root stays where the receiver put it
//   /VMC/Ext/OK (i 1)                      1: tracked (the values above are current)
//   /VMC/Ext/T (f seconds)                 the frame's source timestamp
// packed in order into as few bundles (time tag "immediately") as fit max_bundle_bytes each: two for a
// tracked frame at the default size. A lost frame sends one bundle with only /VMC/Ext/OK (i 0) and
// /VMC/Ext/T, never the last values again: the receiver keeps (or relaxes) its own last pose.
//
// Axes (HeadPoseInUnity): the receiver's Unity frame U is left-handed, Y up: x to the subject's right,
// y up, z out of the subject's face toward the camera, metres, origin at the camera. From gombf's camera
// frame (OpenCV: x right, y down, z forward) that is p_U = −p_cam / 100, and a head-local point p_H (Unity
// axes of the head: x its right, y up, z out of the face; p_H = S·p_model with S = diag(−1, 1, 1)) lands at
// p_U = R_U·p_H + position with R_U = −R_cam_from_model·S: identity for a frontal upright face. As a
// quaternion this is the ICT model's right-handed rotation with (x, y, z, w) → (x, −y, −z, w), the usual
// right-handed → Unity flip of the x axis. Not mirrored: the subject turning to their own left turns the
// avatar to its own left, and EyeBlinkLeft is the subject's left eye, as on an iPhone's ARKit; a receiver's
// mirror option flips both together.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "gombf/geometry/motion_vector.h"
#include "gombf/model/arkit_blendshapes.h"
#include "gombf/tracking/frame_sink.h"
#include "gombf/tracking/detail/blendshape_udp_stream.h"
#include "gombf/tracking/stream_destination.h"

namespace gombf {

inline constexpr int kVmcDefaultPort = 39539;  // a VMC receiver's ("Marionette's") usual port

struct VmcStreamOptions {
  std::string destination;  // HOST[:PORT]; PORT defaults to kVmcDefaultPort
  // The largest bundle (UDP payload). 1472 bytes is what fits into one 1500-byte Ethernet frame after the
  // IP and UDP headers (20 + 8), so a bundle is never fragmented and a lost fragment never loses a whole
  // bundle; the bound is 1500.
  int max_bundle_bytes = 1472;
  void Validate() const;  // fails naming the option: destination syntax, max_bundle_bytes in [256, 65507]
  UdpDestination Destination() const;
};

struct UnityPose {
  Eigen::Vector3d position_m;   // in U (see the header comment)
  Eigen::Quaterniond rotation;  // head-local → U, unit, w ≥ 0
};
UnityPose HeadPoseInUnity(const MotionVector& motion);

class VmcStream : public detail::BlendshapeUdpStream {
 public:
  // `model_expression_names`: FaceModel::expression_names (mapped to ARKit by ArkitBlendshapeMap).
  // Resolves the destination and opens the socket; fails naming the option on a bad destination.
  VmcStream(const VmcStreamOptions& options, const std::vector<std::string>& model_expression_names);
  ~VmcStream() override;

  void Consume(const FrameResult& result) override;
  nlohmann::json Summary() const override;

  // The bundles Consume sends for `result` (for tests and other transports).
  std::vector<std::vector<uint8_t>> EncodeFrame(const FrameResult& result) const;

 private:
  VmcStreamOptions options_;
};

}  // namespace gombf
