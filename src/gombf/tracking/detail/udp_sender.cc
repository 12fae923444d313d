#include "gombf/tracking/detail/udp_sender.h"

#include <netdb.h>
#include <netinet/in.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "gombf/core/error.h"

namespace gombf::detail {

ResolvedUdpAddress ResolveUdpAddress(const UdpDestination& destination, std::string_view what) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_protocol = IPPROTO_UDP;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(destination.port);
  const int status = getaddrinfo(destination.host.c_str(), port.c_str(), &hints, &found);
  GOMBF_CHECK(status == 0 && found != nullptr, "{}: cannot resolve host '{}' ({})", what, destination.host,
              status == 0 ? "no address" : gai_strerror(status));
  ResolvedUdpAddress resolved;
  std::memcpy(&resolved.address, found->ai_addr, found->ai_addrlen);
  resolved.length = found->ai_addrlen;
  resolved.family = found->ai_family;
  freeaddrinfo(found);
  return resolved;
}

UdpSender::UdpSender(const UdpDestination& destination, std::string what)
    : destination_(destination), what_(std::move(what)), address_(ResolveUdpAddress(destination, what_)) {
  socket_ = ::socket(address_.family, SOCK_DGRAM | SOCK_CLOEXEC, IPPROTO_UDP);
  GOMBF_CHECK(socket_ >= 0, "{}: cannot open a UDP socket for {} ({})", what_, destination_.ToString(),
              std::strerror(errno));
}

UdpSender::~UdpSender() {
  if (socket_ >= 0) ::close(socket_);
}

bool UdpSender::Send(std::span<const uint8_t> bytes) {
  const ssize_t sent = ::sendto(socket_, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                                reinterpret_cast<const sockaddr*>(&address_.address), address_.length);
  if (sent != static_cast<ssize_t>(bytes.size())) {
    if (send_errors_ == 0)
      spdlog::warn("{}: sending {} bytes to {} failed ({}); the stream goes on, failures are counted in summary.json",
                   what_, bytes.size(), destination_.ToString(), sent < 0 ? std::strerror(errno) : "short send");
    ++send_errors_;
    return false;
  }
  ++datagrams_sent_;
  bytes_sent_ += static_cast<int64_t>(bytes.size());
  largest_datagram_ = std::max(largest_datagram_, bytes.size());
  return true;
}

nlohmann::json UdpSender::Summary() const {
  return {{"destination", destination_.ToString()},
          {"datagrams", datagrams_sent_},
          {"bytes", bytes_sent_},
          {"largest_datagram_bytes", largest_datagram_},
          {"send_errors", send_errors_}};
}

}  // namespace gombf::detail
