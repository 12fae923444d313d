#include "gombf/tracking/ifacialmocap_stream.h"

#include <fmt/format.h>

#include <cmath>

#include "gombf/core/error.h"
#include "gombf/geometry/rotation.h"
#include "gombf/tracking/detail/udp_sender.h"

namespace gombf {

std::string IFacialMocapName(std::string_view arkit_name) {
  GOMBF_CHECK(ArkitBlendshapeIndex(arkit_name) >= 0,
              "IFacialMocapName: '{}' is not one of the 52 ARKit blendshape names", arkit_name);
  // jawLeft/jawRight/mouthLeft/mouthRight name a direction of motion, not a side of the face.
  if (arkit_name == "jawLeft" || arkit_name == "jawRight" || arkit_name == "mouthLeft" || arkit_name == "mouthRight")
    return std::string(arkit_name);
  for (const auto& [side, suffix] : {std::pair<std::string_view, std::string_view>{"Left", "_L"}, {"Right", "_R"}}) {
    if (arkit_name.ends_with(side))
      return std::string(arkit_name.substr(0, arkit_name.size() - side.size())) + std::string(suffix);
  }
  return std::string(arkit_name);
}

void IFacialMocapStreamOptions::Validate() const { Destination(); }

UdpDestination IFacialMocapStreamOptions::Destination() const {
  return ParseUdpDestination(destination, kIFacialMocapDefaultPort, "--ifacialmocap");
}

IFacialMocapStream::IFacialMocapStream(const IFacialMocapStreamOptions& options,
                                       const std::vector<std::string>& model_expression_names)
    : BlendshapeUdpStream(model_expression_names, "--ifacialmocap", IFacialMocapName,
                          detail::Validated(options).Destination()) {}

IFacialMocapStream::~IFacialMocapStream() = default;

std::string IFacialMocapStream::EncodeFrame(const FrameResult& result) const {
  if (!result.success || !result.motion.AllFinite()) return {};
  const std::array<float, kArkitBlendshapeCount> values = blendshape_map().Map(result.motion.expression());
  std::string text;
  text.reserve(1024);
  for (int i = 0; i < kArkitBlendshapeCount; ++i)
    fmt::format_to(std::back_inserter(text), "{}-{}|", wire_name(i), static_cast<int>(std::lround(values[i] * 100.0f)));
  const EulerAngles angles = result.motion.euler();
  const auto t = result.motion.translation_cm();
  // Camera (x right, y down, z forward) → the camera-facing frame (x right, y up, z toward the viewer), m.
  fmt::format_to(std::back_inserter(text), "=head#{:.4f},{:.4f},{:.4f},{:.5f},{:.5f},{:.5f}|", Degrees(angles.pitch),
                 Degrees(angles.yaw), Degrees(angles.roll), t[0] / 100.0, -t[1] / 100.0, -t[2] / 100.0);
  text += "rightEye#0,0,0|leftEye#0,0,0|";
  return text;
}

void IFacialMocapStream::Consume(const FrameResult& result) {
  const std::string text = EncodeFrame(result);
  if (text.empty()) {
    ++lost_frames_;
    return;
  }
  sender().Send({reinterpret_cast<const uint8_t*>(text.data()), text.size()});
  ++tracked_frames_;
}

nlohmann::json IFacialMocapStream::Summary() const { return CountsSummary("ifacialmocap", "lost_frames_not_sent"); }

}  // namespace gombf
