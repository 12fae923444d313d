// A UDP socket that sends datagrams to one destination without ever stalling the tracking loop.
#pragma once

#include <nlohmann/json.hpp>

#include <sys/socket.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "gombf/tracking/stream_destination.h"

namespace gombf::detail {

struct ResolvedUdpAddress {
  sockaddr_storage address{};
  socklen_t length = 0;
  int family = 0;
};

// The first address getaddrinfo gives for the destination (IPv4 or IPv6, UDP). Fails naming `what`,
// the host and the resolver's message.
ResolvedUdpAddress ResolveUdpAddress(const UdpDestination& destination, std::string_view what);

class UdpSender {
 public:
  UdpSender(const UdpDestination& destination, std::string what);
  ~UdpSender();
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;

  // Sends one datagram. The socket is not connected, so a receiver that is not (yet) listening costs
  // nothing (no ICMP error comes back to a later send); a full send buffer or a network error drops the
  // datagram, is counted, and the first one is logged. Returns whether the datagram left.
  bool Send(std::span<const uint8_t> bytes);

  const UdpDestination& destination() const { return destination_; }
  int64_t datagrams_sent() const { return datagrams_sent_; }
  int64_t bytes_sent() const { return bytes_sent_; }
  int64_t send_errors() const { return send_errors_; }
  size_t largest_datagram() const { return largest_datagram_; }
  // The counts above and the destination, as every stream's summary.json entry reports them.
  nlohmann::json Summary() const;

 private:
  UdpDestination destination_;
  std::string what_;
  ResolvedUdpAddress address_;
  int socket_ = -1;
  int64_t datagrams_sent_ = 0;
  int64_t bytes_sent_ = 0;
  int64_t send_errors_ = 0;
  size_t largest_datagram_ = 0;
};

}  // namespace gombf::detail
