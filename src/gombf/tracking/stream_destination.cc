#include "gombf/tracking/stream_destination.h"

#include <fmt/format.h>

#include <charconv>

#include "gombf/core/error.h"
#include "gombf/tracking/detail/udp_sender.h"

namespace gombf {

std::string UdpDestination::ToString() const {
  return host.find(':') != std::string::npos ? fmt::format("[{}]:{}", host, port) : fmt::format("{}:{}", host, port);
}

UdpDestination ParseUdpDestination(std::string_view text, int default_port, std::string_view what) {
  auto fail = [&](std::string_view reason) -> UdpDestination {
    Fail("{}: '{}' is not HOST[:PORT] ({})", what, text, reason);
  };
  UdpDestination destination;
  std::string_view port_text;
  if (!text.empty() && text.front() == '[') {
    const size_t close = text.find(']');
    if (close == std::string_view::npos) return fail("no ']' after the IPv6 address");
    destination.host = std::string(text.substr(1, close - 1));
    const std::string_view rest = text.substr(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') return fail("only ':PORT' may follow ']'");
      port_text = rest.substr(1);
      if (port_text.empty()) return fail("no port after ':'");
    }
  } else {
    const size_t first_colon = text.find(':');
    const bool bare_ipv6 =
        first_colon != std::string_view::npos && text.find(':', first_colon + 1) != std::string_view::npos;
    if (first_colon == std::string_view::npos || bare_ipv6) {
      destination.host = std::string(text);
    } else {
      destination.host = std::string(text.substr(0, first_colon));
      port_text = text.substr(first_colon + 1);
      if (port_text.empty()) return fail("no port after ':'");
    }
  }
  if (destination.host.empty()) return fail("no host");
  for (const char c : destination.host) {
    if (c <= ' ' || c == '/' || c == '[' || c == ']') return fail("the host holds a space, '/' or a bracket");
  }
  destination.port = default_port;
  if (!port_text.empty()) {
    long long port = 0;
    const auto [end, error] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
    if (error != std::errc() || end != port_text.data() + port_text.size())
      return fail(fmt::format("port '{}' is not a decimal integer", port_text));
    if (port < 1 || port > 65535) return fail(fmt::format("port {} is not in [1, 65535]", port));
    destination.port = static_cast<int>(port);
  }
  return destination;
}

void CheckUdpDestinationResolves(const UdpDestination& destination, std::string_view what) {
  detail::ResolveUdpAddress(destination, what);
}

}  // namespace gombf
