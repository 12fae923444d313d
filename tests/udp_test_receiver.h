// For the live-stream tests: a UDP socket on 127.0.0.1 at a port the system picks, and an OSC 1.0 decoder
// written from the specification independently of the library's encoder (tracking/detail/osc_encoding.h),
// so a test decodes what a receiver would see.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace gombf::testing {

class UdpTestReceiver {
 public:
  UdpTestReceiver() {
    socket_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    if (socket_ < 0) throw std::runtime_error("UdpTestReceiver: socket() failed");
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    address.sin_port = 0;  // any free port
    if (::bind(socket_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0)
      throw std::runtime_error("UdpTestReceiver: bind() failed");
    socklen_t length = sizeof address;
    ::getsockname(socket_, reinterpret_cast<sockaddr*>(&address), &length);
    port_ = ntohs(address.sin_port);
    // A whole tracked run can arrive before the test reads it: room for thousands of datagrams.
    const int buffer_bytes = 8 << 20;
    ::setsockopt(socket_, SOL_SOCKET, SO_RCVBUF, &buffer_bytes, sizeof buffer_bytes);
  }
  ~UdpTestReceiver() { ::close(socket_); }
  UdpTestReceiver(const UdpTestReceiver&) = delete;
  UdpTestReceiver& operator=(const UdpTestReceiver&) = delete;

  int port() const { return port_; }
  std::string destination() const { return "127.0.0.1:" + std::to_string(port_); }

  // The next datagram, or nothing after `timeout_ms`.
  std::optional<std::vector<uint8_t>> Receive(int timeout_ms = 2000) {
    timeval timeout{timeout_ms / 1000, (timeout_ms % 1000) * 1000};
    ::setsockopt(socket_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    std::vector<uint8_t> buffer(65536);
    const ssize_t n = ::recv(socket_, buffer.data(), buffer.size(), 0);
    if (n < 0) return std::nullopt;
    buffer.resize(static_cast<size_t>(n));
    return buffer;
  }

  // Every datagram until none arrives for `quiet_ms` (the first may take `first_ms`). Loopback delivers a
  // datagram into this socket's buffer before sendto returns, so a short quiet time loses nothing.
  std::vector<std::vector<uint8_t>> ReceiveAll(int quiet_ms = 50, int first_ms = 2000) {
    std::vector<std::vector<uint8_t>> all;
    while (auto datagram = Receive(all.empty() ? first_ms : quiet_ms)) all.push_back(std::move(*datagram));
    return all;
  }

 private:
  int socket_ = -1;
  int port_ = 0;
};

using OscArgument = std::variant<int32_t, float, std::string>;

struct OscDecoded {
  std::string address;
  std::string type_tags;  // without the leading ','
  std::vector<OscArgument> arguments;
  float FloatAt(size_t i) const { return std::get<float>(arguments.at(i)); }
  int32_t IntAt(size_t i) const { return std::get<int32_t>(arguments.at(i)); }
  const std::string& StringAt(size_t i) const { return std::get<std::string>(arguments.at(i)); }
};

namespace detail_osc {
inline uint32_t BigEndian32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}
// A NUL-terminated string padded to 4 bytes, starting at `offset`; advances it. Throws on a malformed one.
inline std::string PaddedString(const std::vector<uint8_t>& bytes, size_t& offset, size_t end) {
  size_t nul = offset;
  while (nul < end && bytes[nul] != 0) ++nul;
  if (nul >= end) throw std::runtime_error("OSC: unterminated string");
  std::string text(bytes.begin() + offset, bytes.begin() + nul);
  const size_t next = offset + (text.size() / 4 + 1) * 4;
  if (next > end) throw std::runtime_error("OSC: string padding past the end");
  for (size_t i = nul; i < next; ++i)
    if (bytes[i] != 0) throw std::runtime_error("OSC: non-NUL padding");
  offset = next;
  return text;
}
}  // namespace detail_osc

// One OSC message occupying bytes[begin, end) exactly; throws on anything malformed.
inline OscDecoded DecodeOscMessage(const std::vector<uint8_t>& bytes, size_t begin, size_t end) {
  using namespace detail_osc;
  if ((end - begin) % 4 != 0) throw std::runtime_error("OSC: message size not a multiple of 4");
  OscDecoded message;
  size_t offset = begin;
  message.address = PaddedString(bytes, offset, end);
  if (message.address.empty() || message.address[0] != '/') throw std::runtime_error("OSC: bad address");
  const std::string tags = PaddedString(bytes, offset, end);
  if (tags.empty() || tags[0] != ',') throw std::runtime_error("OSC: no type tags");
  message.type_tags = tags.substr(1);
  for (const char tag : message.type_tags) {
    if (tag == 's') {
      message.arguments.emplace_back(PaddedString(bytes, offset, end));
      continue;
    }
    if (offset + 4 > end) throw std::runtime_error("OSC: argument past the end");
    const uint32_t word = BigEndian32(&bytes[offset]);
    offset += 4;
    if (tag == 'i') {
      message.arguments.emplace_back(static_cast<int32_t>(word));
    } else if (tag == 'f') {
      float value;
      std::memcpy(&value, &word, 4);
      message.arguments.emplace_back(value);
    } else {
      throw std::runtime_error(std::string("OSC: unexpected type tag ") + tag);
    }
  }
  if (offset != end) throw std::runtime_error("OSC: bytes after the last argument");
  return message;
}

struct OscBundleDecoded {
  uint64_t time_tag = 0;
  std::vector<OscDecoded> messages;
};

// A datagram holding one bundle of messages (no nested bundles); throws on anything malformed.
inline OscBundleDecoded DecodeOscBundle(const std::vector<uint8_t>& bytes) {
  using namespace detail_osc;
  static const char kHeader[8] = {'#', 'b', 'u', 'n', 'd', 'l', 'e', 0};
  if (bytes.size() < 16 || std::memcmp(bytes.data(), kHeader, 8) != 0) throw std::runtime_error("OSC: not a bundle");
  OscBundleDecoded bundle;
  bundle.time_tag = (uint64_t{BigEndian32(&bytes[8])} << 32) | BigEndian32(&bytes[12]);
  size_t offset = 16;
  while (offset < bytes.size()) {
    if (offset + 4 > bytes.size()) throw std::runtime_error("OSC: element size past the end");
    const size_t size = BigEndian32(&bytes[offset]);
    offset += 4;
    if (size == 0 || offset + size > bytes.size()) throw std::runtime_error("OSC: element past the end");
    bundle.messages.push_back(DecodeOscMessage(bytes, offset, offset + size));
    offset += size;
  }
  return bundle;
}

}  // namespace gombf::testing
