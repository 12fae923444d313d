// gombf's single error type: every bad input becomes one of these, with a message that names the
// thing (file, field, option) and the reason. The CLI prints what() and exits non-zero.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace gombf {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Throws gombf::Error with a fmt-formatted message.
template <typename... Args>
[[noreturn]] void Fail(fmt::format_string<Args...> format, Args&&... args) {
  throw Error(fmt::format(format, std::forward<Args>(args)...));
}

// Checks a condition that depends on user input (not a programming error).
#define GOMBF_CHECK(condition, ...)               \
  do {                                            \
    if (!(condition)) ::gombf::Fail(__VA_ARGS__); \
  } while (0)

}  // namespace gombf
