// The few lines of Open Sound Control 1.0 the VMC stream needs (opensoundcontrol.org, "OSC 1.0
// specification"): messages with int32 ('i'), float32 ('f') and string ('s') arguments, and bundles with
// the "immediately" time tag. Written here rather than taken from liblo or oscpack (README "Live
// streaming": why): the whole encoding is big-endian 32-bit words and NUL-padded strings.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace gombf::detail {

// "#bundle\0" + the 8-byte time tag.
inline constexpr size_t kOscBundleHeaderBytes = 16;
// The time tag 0x0000000000000001: "process immediately" (OSC 1.0, "Temporal Semantics").
inline constexpr uint64_t kOscTimeTagImmediately = 1;

// One OSC message: the address pattern, the type tag string (",sf..."), then the arguments. Strings are
// NUL-terminated and padded with NULs to a multiple of 4 bytes; numbers are 4-byte big-endian.
class OscMessage {
 public:
  // `address` must start with '/'; it and every string argument must not hold a NUL byte.
  explicit OscMessage(std::string_view address);
  OscMessage& AddString(std::string_view value);
  OscMessage& AddFloat(float value);
  OscMessage& AddInt(int32_t value);
  std::vector<uint8_t> Encode() const;

 private:
  std::string address_;
  std::string type_tags_ = ",";
  std::vector<uint8_t> arguments_;
};

// Packs encoded messages, keeping their order, into bundles of at most `max_bytes` each (header, then per
// message a 4-byte big-endian size and the message): every bundle takes as many messages as fit. Fails
// naming the sizes if one message cannot fit into a bundle of `max_bytes`.
std::vector<std::vector<uint8_t>> PackOscBundles(const std::vector<std::vector<uint8_t>>& messages, size_t max_bytes);

}  // namespace gombf::detail
