// What the VMC and iFacialMocap streams share: the ARKit map of the model's expressions, each ARKit
// blendshape's name on the wire, the UDP sender, and the frame counts their summary.json entries report.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "gombf/model/arkit_blendshapes.h"
#include "gombf/tracking/frame_sink.h"
#include "gombf/tracking/stream_destination.h"

namespace gombf::detail {

class UdpSender;

// `options` once its Validate() passed (it fails naming the bad option): a stream's constructor validates its
// options this way before the base below resolves their destination.
template <typename StreamOptions>
const StreamOptions& Validated(const StreamOptions& options) {
  options.Validate();
  return options;
}

class BlendshapeUdpStream : public FrameSink {
 public:
  ~BlendshapeUdpStream() override;

 protected:
  // `option` (e.g. "--vmc") starts every error message; `wire_name` turns an ARKit name into the
  // protocol's. Maps the model's expressions to ARKit (fails naming the option when they do not fit),
  // then resolves the destination and opens the socket.
  BlendshapeUdpStream(const std::vector<std::string>& model_expression_names, std::string_view option,
                      std::string (*wire_name)(std::string_view arkit_name), const UdpDestination& destination);

  const ArkitBlendshapeMap& blendshape_map() const { return blendshape_map_; }
  // The wire name of ARKit blendshape i (ArkitBlendshapeNames() order).
  const std::string& wire_name(int i) const { return wire_names_[i]; }
  UdpSender& sender() const { return *sender_; }
  // The sender's counts and destination, `protocol`, the tracked frames sent and the lost frames under
  // `lost_key`.
  nlohmann::json CountsSummary(std::string_view protocol, std::string_view lost_key) const;

  int64_t tracked_frames_ = 0;
  int64_t lost_frames_ = 0;

 private:
  ArkitBlendshapeMap blendshape_map_;
  std::array<std::string, kArkitBlendshapeCount> wire_names_;
  std::unique_ptr<UdpSender> sender_;
};

}  // namespace gombf::detail
