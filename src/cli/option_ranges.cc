#include "cli/option_ranges.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <optional>

#include "cli/list_options.h"
#include "gombf/core/thread_count.h"

namespace gombf::cli {

namespace {

std::string Trimmed(const std::string& text) {
  const size_t begin = text.find_first_not_of(" \t");
  if (begin == std::string::npos) return {};
  const size_t end = text.find_last_not_of(" \t");
  return text.substr(begin, end - begin + 1);
}

std::optional<long long> ParseInteger(const std::string& text) {
  const std::string t = Trimmed(text);
  const char* begin = t.data();
  if (!t.empty() && t.front() == '+') ++begin;
  long long value = 0;
  const auto [end, error] = std::from_chars(begin, t.data() + t.size(), value);
  if (error != std::errc{} || end != t.data() + t.size() || begin == end) return std::nullopt;
  return value;
}

std::optional<double> ParseNumber(const std::string& text) {
  const std::string t = Trimmed(text);
  if (t.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size()) return std::nullopt;
  return value;  // may be NaN or ±inf (checked by the caller, with the value in the message)
}

std::string IntegerRange(long long lo, long long hi) { return fmt::format("[{}, {}]", lo, hi); }
std::string NumberRange(double lo, double hi, bool open_low) {
  return fmt::format("{}{:.10g}, {:.10g}]", open_low ? "(" : "[", lo, hi);
}

// "" if `text` is an integer in [lo, hi], else the reason.
std::string CheckInteger(const std::string& text, long long lo, long long hi) {
  const std::optional<long long> value = ParseInteger(text);
  if (!value) {
    // An integer beyond long long, or a number with a fraction: say which.
    const std::optional<double> number = ParseNumber(text);
    if (number && std::isfinite(*number) && std::floor(*number) == *number)
      return fmt::format("{} is not in {}", Trimmed(text), IntegerRange(lo, hi));
    return fmt::format("'{}' is not an integer in {}", text, IntegerRange(lo, hi));
  }
  if (*value < lo || *value > hi) return fmt::format("{} is not in {}", *value, IntegerRange(lo, hi));
  return {};
}

std::string CheckNumber(const std::string& text, double lo, double hi, bool open_low) {
  const std::optional<double> value = ParseNumber(text);
  const std::string range = NumberRange(lo, hi, open_low);
  if (!value) return fmt::format("'{}' is not a number in {}", text, range);
  if (!std::isfinite(*value)) return fmt::format("{} is not a finite number in {}", Trimmed(text), range);
  if ((open_low ? *value <= lo : *value < lo) || *value > hi)
    return fmt::format("{} is not in {}", Trimmed(text), range);
  return {};
}

std::string CheckCount(size_t items, int min_items, int max_items, const std::string& text) {
  if (static_cast<int>(items) >= min_items && static_cast<int>(items) <= max_items) return {};
  if (min_items == max_items) return fmt::format("'{}' has {} item(s), not {}", text, items, min_items);
  return fmt::format("'{}' has {} item(s), not {} to {}", text, items, min_items, max_items);
}

}  // namespace

CLI::Validator IntegerIn(long long lo, long long hi) {
  return CLI::Validator([lo, hi](std::string& text) { return CheckInteger(text, lo, hi); }, IntegerRange(lo, hi));
}

CLI::Validator IntegerInOr(long long special, long long lo, long long hi) {
  const std::string range = fmt::format("{} or {}", special, IntegerRange(lo, hi));
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const std::optional<long long> value = ParseInteger(text);
        if (value && *value == special) return {};
        if (!CheckInteger(text, lo, hi).empty())
          return value ? fmt::format("{} is not {}", *value, range)
                       : fmt::format("'{}' is not an integer: {}", text, range);
        return {};
      },
      range);
}

CLI::Validator IntegerOneOf(std::vector<long long> allowed) {
  std::string list;
  for (long long v : allowed) list += (list.empty() ? "" : ", ") + std::to_string(v);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const std::optional<long long> value = ParseInteger(text);
        for (long long v : allowed)
          if (value && *value == v) return {};
        return fmt::format("{} is not one of {{{}}}", value ? std::to_string(*value) : "'" + text + "'", list);
      },
      "{" + list + "}");
}

CLI::Validator NumberIn(double lo, double hi) {
  return CLI::Validator([lo, hi](std::string& text) { return CheckNumber(text, lo, hi, false); },
                        NumberRange(lo, hi, false));
}

CLI::Validator PositiveUpTo(double hi) {
  return CLI::Validator([hi](std::string& text) { return CheckNumber(text, 0, hi, true); }, NumberRange(0, hi, true));
}

CLI::Validator Seed() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::string t = Trimmed(text);
        uint64_t value = 0;
        const auto [end, error] = std::from_chars(t.data(), t.data() + t.size(), value);
        if (error == std::errc{} && end == t.data() + t.size() && !t.empty()) return {};
        return fmt::format("'{}' is not an integer in [0, {}]", text, UINT64_MAX);
      },
      "[0, 2^64-1]");
}

CLI::Validator NumberListIn(double lo, double hi, bool open_low, int min_items, int max_items) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const std::vector<std::string> items = SplitCommaList(text);
        if (std::string count = CheckCount(items.size(), min_items, max_items, text); !count.empty()) return count;
        for (const std::string& item : items)
          if (std::string error = CheckNumber(item, lo, hi, open_low); !error.empty())
            return fmt::format("in '{}': {}", text, error);
        return {};
      },
      "LIST in " + NumberRange(lo, hi, open_low));
}

CLI::Validator IntegerListIn(long long lo, long long hi, int min_items, int max_items) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const std::vector<std::string> items = SplitCommaList(text);
        if (std::string count = CheckCount(items.size(), min_items, max_items, text); !count.empty()) return count;
        for (const std::string& item : items)
          if (std::string error = CheckInteger(item, lo, hi); !error.empty())
            return fmt::format("in '{}': {}", text, error);
        return {};
      },
      "LIST in " + IntegerRange(lo, hi));
}

CLI::Validator SizeIn(int lo, int hi) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const size_t x = text.find_first_of("xX");
        if (x == std::string::npos)
          return fmt::format("'{}' is not WIDTHxHEIGHT with sides in {}", text, IntegerRange(lo, hi));
        for (const std::string& side : {text.substr(0, x), text.substr(x + 1)})
          if (std::string error = CheckInteger(side, lo, hi); !error.empty())
            return fmt::format("in '{}': {}", text, error);
        return {};
      },
      "WxH in " + IntegerRange(lo, hi));
}

CLI::Option* AddThreadsOption(CLI::App* command, int& threads, const std::string& description) {
  return command->add_option("--threads", threads, description)->check(IntegerIn(0, kMaxThreads));
}

int ResolveThreads(int requested) { return std::clamp(ResolveThreadCount(requested), 1, kMaxThreads); }

}  // namespace gombf::cli
