// `gombf track --ifacialmocap HOST[:PORT]`: every tracked frame in the text format of the iFacialMocap iOS
// app (ifacialmocap.com, "for developer"), one UDP datagram per frame, which VSeeFace, VMagicMirror and
// other avatar tools read in place of the phone:
//
//   eyeBlink_L-37|eyeLookDown_L-0|...|tongueOut-0|=head#PITCH,YAW,ROLL,X,Y,Z|rightEye#0,0,0|leftEye#0,0,0|
//
// * 52 `name-value` items, each followed by '|', in ARKit's order (model/arkit_blendshapes.h): the ARKit
//   name with a final Left/Right written _L/_R (eyeBlinkLeft → eyeBlink_L; jawLeft, mouthLeft and their
//   Right twins are directions and stay), the value an integer in [0, 100] (the [0, 1] weight × 100,
//   rounded).
// * `=head#` the head rotation in degrees, X = pitch (positive: chin down), Y = yaw (positive: nose to the
//   image's right, the subject's left), Z = roll (positive: counter-clockwise in the image): gombf's own
//   angles (geometry/rotation.h), which are the rotation of the face in the right-handed, camera-facing
//   frame (x to the subject's left, y up, z toward the camera) that ARKit's face anchor uses; then the
//   position of the head in that frame, metres, camera at the origin (z < 0: in front of it).
// * `rightEye#`, `leftEye#`: eye rotations; gombf regresses gaze as the eyeLook* blendshapes only, so these
//   are 0,0,0 (receivers that animate eyes from the blendshapes, like VSeeFace, are unaffected).
// Numbers use '.' whatever the locale. A lost frame sends nothing: this format has no "lost" flag, and a
// receiver holds its last pose, so silence is what the phone app does when it loses the face.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "gombf/model/arkit_blendshapes.h"
#include "gombf/tracking/frame_sink.h"
#include "gombf/tracking/detail/blendshape_udp_stream.h"
#include "gombf/tracking/stream_destination.h"

namespace gombf {

inline constexpr int kIFacialMocapDefaultPort = 49983;  // the port the app and its receivers use

// eyeBlinkLeft → eyeBlink_L, browInnerUp → browInnerUp, jawLeft → jawLeft. Fails on a non-ARKit name.
std::string IFacialMocapName(std::string_view arkit_name);

struct IFacialMocapStreamOptions {
  std::string destination;  // HOST[:PORT]; PORT defaults to kIFacialMocapDefaultPort
  void Validate() const;    // fails naming the option
  UdpDestination Destination() const;
};

class IFacialMocapStream : public detail::BlendshapeUdpStream {
 public:
  IFacialMocapStream(const IFacialMocapStreamOptions& options, const std::vector<std::string>& model_expression_names);
  ~IFacialMocapStream() override;

  void Consume(const FrameResult& result) override;
  nlohmann::json Summary() const override;

  // The datagram Consume sends for `result`; empty for a lost frame (nothing is sent).
  std::string EncodeFrame(const FrameResult& result) const;
};

}  // namespace gombf
