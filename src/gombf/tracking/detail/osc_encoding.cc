#include "gombf/tracking/detail/osc_encoding.h"

#include <bit>
#include <cstring>

#include "gombf/core/error.h"

namespace gombf::detail {
namespace {

void AppendBigEndian32(std::vector<uint8_t>& out, uint32_t value) {
  out.push_back(static_cast<uint8_t>(value >> 24));
  out.push_back(static_cast<uint8_t>(value >> 16));
  out.push_back(static_cast<uint8_t>(value >> 8));
  out.push_back(static_cast<uint8_t>(value));
}

void AppendPaddedString(std::vector<uint8_t>& out, std::string_view text) {
  out.insert(out.end(), text.begin(), text.end());
  // At least one NUL terminates the string; more pad it to a 4-byte boundary.
  const size_t padded = (text.size() / 4 + 1) * 4;
  out.insert(out.end(), padded - text.size(), 0);
}

void CheckNoNul(std::string_view text, std::string_view what) {
  GOMBF_CHECK(text.find('\0') == std::string_view::npos, "OSC {} '{}' holds a NUL byte", what, text);
}

}  // namespace

OscMessage::OscMessage(std::string_view address) : address_(address) {
  GOMBF_CHECK(!address_.empty() && address_[0] == '/', "OSC address '{}' does not start with '/'", address_);
  CheckNoNul(address_, "address");
}

OscMessage& OscMessage::AddString(std::string_view value) {
  CheckNoNul(value, "string argument");
  type_tags_ += 's';
  AppendPaddedString(arguments_, value);
  return *this;
}

OscMessage& OscMessage::AddFloat(float value) {
  type_tags_ += 'f';
  AppendBigEndian32(arguments_, std::bit_cast<uint32_t>(value));
  return *this;
}

OscMessage& OscMessage::AddInt(int32_t value) {
  type_tags_ += 'i';
  AppendBigEndian32(arguments_, static_cast<uint32_t>(value));
  return *this;
}

std::vector<uint8_t> OscMessage::Encode() const {
  std::vector<uint8_t> out;
  out.reserve(address_.size() + type_tags_.size() + arguments_.size() + 8);
  AppendPaddedString(out, address_);
  AppendPaddedString(out, type_tags_);
  out.insert(out.end(), arguments_.begin(), arguments_.end());
  return out;
}

std::vector<std::vector<uint8_t>> PackOscBundles(const std::vector<std::vector<uint8_t>>& messages, size_t max_bytes) {
  std::vector<std::vector<uint8_t>> bundles;
  auto start_bundle = [&] {
    std::vector<uint8_t>& bundle = bundles.emplace_back();
    AppendPaddedString(bundle, "#bundle");
    AppendBigEndian32(bundle, static_cast<uint32_t>(kOscTimeTagImmediately >> 32));
    AppendBigEndian32(bundle, static_cast<uint32_t>(kOscTimeTagImmediately));
  };
  for (const std::vector<uint8_t>& message : messages) {
    const size_t element_bytes = 4 + message.size();
    GOMBF_CHECK(kOscBundleHeaderBytes + element_bytes <= max_bytes,
                "OSC message of {} bytes does not fit into a bundle of at most {} bytes", message.size(), max_bytes);
    if (bundles.empty() || bundles.back().size() + element_bytes > max_bytes) start_bundle();
    AppendBigEndian32(bundles.back(), static_cast<uint32_t>(message.size()));
    bundles.back().insert(bundles.back().end(), message.begin(), message.end());
  }
  return bundles;
}

}  // namespace gombf::detail
