#include "gombf/io/pts.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <vector>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"

namespace gombf {

namespace {

struct Line {
  int number;             // 1-based
  std::string_view text;  // trimmed
};

std::string_view Trim(std::string_view text) {
  const auto is_space = [](char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
  };
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  return text;
}

// Non-blank lines, trimmed, with their numbers.
std::vector<Line> NonBlankLines(std::string_view text) {
  std::vector<Line> lines;
  int number = 0;
  while (!text.empty() || number == 0) {
    ++number;
    const size_t end = text.find('\n');
    const std::string_view line = Trim(text.substr(0, end));
    if (!line.empty()) lines.push_back({number, line});
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
  return lines;
}

// Shortens a line quoted in an error message (fuzzed or binary input can be huge).
std::string Quote(std::string_view text) {
  std::string quoted;
  for (char c : text.substr(0, 60)) quoted.push_back(static_cast<unsigned char>(c) < 32 ? '?' : c);
  if (text.size() > 60) quoted += "…";
  return "'" + quoted + "'";
}

bool ParseDouble(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
  return result.ec == std::errc() && result.ptr == token.data() + token.size() && std::isfinite(value);
}

// "x y" with exactly two finite numbers.
bool ParsePoint(std::string_view text, double& x, double& y) {
  const size_t split = text.find_first_of(" \t");
  if (split == std::string_view::npos) return false;
  const std::string_view first = text.substr(0, split);
  const std::string_view second = Trim(text.substr(split));
  if (second.find_first_of(" \t") != std::string_view::npos) return false;
  return ParseDouble(first, x) && ParseDouble(second, y);
}

// "key: value" header line; returns false when the line is not of that form.
bool HeaderValue(std::string_view line, std::string_view key, std::string_view& value) {
  if (line.substr(0, key.size()) != key) return false;
  std::string_view rest = Trim(line.substr(key.size()));
  if (rest.empty() || rest.front() != ':') return false;
  value = Trim(rest.substr(1));
  return true;
}

}  // namespace

Landmarks2D ParsePts(std::string_view text, const std::string& name) {
  const std::vector<Line> lines = NonBlankLines(text);
  GOMBF_CHECK(!lines.empty(), "{}: empty .pts file: expected {} points", name, kNumLandmarks);
  size_t at = 0;
  bool braced = false;
  std::string_view value;
  // Optional header, in iBUG order: version, n_points, '{'.
  if (HeaderValue(lines[at].text, "version", value)) {
    // 300VW writes "version: 1.0", 300-W "version: 1": the same format.
    double version = 0;
    GOMBF_CHECK(ParseDouble(value, version) && version == 1.0, "{}:{}: expected 'version: 1', found {}", name,
                lines[at].number, Quote(lines[at].text));
    ++at;
  }
  if (at < lines.size() && HeaderValue(lines[at].text, "n_points", value)) {
    int count = -1;
    const auto result = std::from_chars(value.data(), value.data() + value.size(), count);
    GOMBF_CHECK(result.ec == std::errc() && result.ptr == value.data() + value.size(),
                "{}:{}: expected 'n_points: {}', found {}", name, lines[at].number, kNumLandmarks,
                Quote(lines[at].text));
    GOMBF_CHECK(count == kNumLandmarks, "{}:{}: expected {} points (iBUG 68-point markup), found n_points: {}", name,
                lines[at].number, kNumLandmarks, count);
    ++at;
    GOMBF_CHECK(at < lines.size() && lines[at].text == "{", "{}:{}: expected '{{' after the n_points line, found {}",
                name, at < lines.size() ? lines[at].number : lines.back().number + 1,
                at < lines.size() ? Quote(lines[at].text) : "end of file");
  } else if (at > 0) {
    Fail("{}:{}: expected 'n_points: {}' after the version line, found {}", name,
         at < lines.size() ? lines[at].number : lines.back().number + 1, kNumLandmarks,
         at < lines.size() ? Quote(lines[at].text) : "end of file");
  }
  if (at < lines.size() && lines[at].text == "{") {
    braced = true;
    ++at;
  }
  Landmarks2D points;
  for (int i = 0; i < kNumLandmarks; ++i, ++at) {
    GOMBF_CHECK(at < lines.size(), "{}:{}: expected {} points, found {} (file ends early)", name,
                lines.back().number + 1, kNumLandmarks, i);
    const Line& line = lines[at];
    if (line.text == "}") Fail("{}:{}: expected {} points, found {} before '}}'", name, line.number, kNumLandmarks, i);
    GOMBF_CHECK(ParsePoint(line.text, points(0, i), points(1, i)),
                "{}:{}: point {}: expected two finite numbers 'x y', found {}", name, line.number, i + 1,
                Quote(line.text));
  }
  if (braced) {
    GOMBF_CHECK(at < lines.size(), "{}:{}: missing closing '}}' after {} points", name, lines.back().number + 1,
                kNumLandmarks);
    const Line& line = lines[at];
    double x, y;
    if (ParsePoint(line.text, x, y))
      Fail("{}:{}: expected {} points, found more (expected '}}', found {})", name, line.number, kNumLandmarks,
           Quote(line.text));
    GOMBF_CHECK(line.text == "}", "{}:{}: missing closing '}}': expected '}}', found {}", name, line.number,
                Quote(line.text));
    ++at;
  }
  if (at < lines.size()) {
    double x, y;
    if (ParsePoint(lines[at].text, x, y))
      Fail("{}:{}: expected {} points, found more", name, lines[at].number, kNumLandmarks);
    Fail("{}:{}: unexpected text after the points: {}", name, lines[at].number, Quote(lines[at].text));
  }
  return points;
}

Landmarks2D ReadPts(const std::filesystem::path& path) {
  CheckReadableFile(path, ".pts file");
  const auto bytes = ReadFileBytes(path);
  return ParsePts(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path.string());
}

std::string FormatPts(const Landmarks2D& points, PtsStyle style) {
  std::string text;
  if (style == PtsStyle::kWithHeader) text = fmt::format("version: 1\nn_points: {}\n{{\n", kNumLandmarks);
  for (int i = 0; i < kNumLandmarks; ++i) {
    GOMBF_CHECK(std::isfinite(points(0, i)) && std::isfinite(points(1, i)),
                "cannot write .pts: point {} is not finite ({}, {})", i + 1, points(0, i), points(1, i));
    // fmt's "{}" is the shortest representation that parses back to the same double.
    text += fmt::format("{} {}\n", points(0, i), points(1, i));
  }
  if (style == PtsStyle::kWithHeader) text += "}\n";
  return text;
}

void WritePts(const std::filesystem::path& path, const Landmarks2D& points, PtsStyle style) {
  std::string text;
  try {
    text = FormatPts(points, style);
  } catch (const Error& e) {
    Fail("{}: {}", path.string(), e.what());
  }
  WriteTextFileAtomically(path, text);
}

}  // namespace gombf
