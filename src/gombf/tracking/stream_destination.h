// Where a live stream goes: HOST[:PORT] as a user writes it on the command line (`--vmc 127.0.0.1:39539`).
#pragma once

#include <string>
#include <string_view>

namespace gombf {

struct UdpDestination {
  std::string host;              // a name or a numeric IPv4 / IPv6 address (without brackets)
  int port = 0;                  // 1..65535
  std::string ToString() const;  // "host:port", "[v6]:port"
};

// "HOST", "HOST:PORT", "[IPV6]" or "[IPV6]:PORT" (an IPv6 address without brackets, e.g. "::1", is a host
// without a port). PORT is a decimal integer in [1, 65535]; absent, `default_port`. Fails with a message
// starting with `what` (the option, e.g. "--vmc"), naming the text and what is wrong with it.
UdpDestination ParseUdpDestination(std::string_view text, int default_port, std::string_view what);

// Fails, naming `what`, the host and the resolver's reason, unless the host resolves to an address a UDP
// socket can send to. Lets a command refuse a bad host before it loads anything.
void CheckUdpDestinationResolves(const UdpDestination& destination, std::string_view what);

}  // namespace gombf
