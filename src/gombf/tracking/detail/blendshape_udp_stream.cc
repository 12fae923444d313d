#include "gombf/tracking/detail/blendshape_udp_stream.h"

#include "gombf/core/error.h"
#include "gombf/tracking/detail/udp_sender.h"

namespace gombf::detail {

namespace {

ArkitBlendshapeMap StreamBlendshapeMap(const std::vector<std::string>& model_expression_names,
                                       std::string_view option) {
  try {
    return ArkitBlendshapeMap(model_expression_names);
  } catch (const Error& e) {
    Fail("{}: the face model's expressions cannot be streamed as ARKit blendshapes: {}", option, e.what());
  }
}

}  // namespace

BlendshapeUdpStream::BlendshapeUdpStream(const std::vector<std::string>& model_expression_names,
                                         std::string_view option, std::string (*wire_name)(std::string_view),
                                         const UdpDestination& destination)
    : blendshape_map_(StreamBlendshapeMap(model_expression_names, option)) {
  const auto names = ArkitBlendshapeNames();
  for (int i = 0; i < kArkitBlendshapeCount; ++i) wire_names_[i] = wire_name(names[i]);
  sender_ = std::make_unique<UdpSender>(destination, std::string(option));
}

BlendshapeUdpStream::~BlendshapeUdpStream() = default;

nlohmann::json BlendshapeUdpStream::CountsSummary(std::string_view protocol, std::string_view lost_key) const {
  nlohmann::json summary = sender_->Summary();
  summary["protocol"] = protocol;
  summary["tracked_frames"] = tracked_frames_;
  summary[std::string(lost_key)] = lost_frames_;
  return summary;
}

}  // namespace gombf::detail
