#include "gombf/core/markdown_table.h"

#include <fmt/format.h>

#include <cmath>

#include "gombf/core/error.h"

namespace gombf {

namespace {
std::string Line(const std::vector<std::string>& cells) {
  std::string text = "|";
  for (const std::string& cell : cells) text += " " + cell + " |";
  return text + "\n";
}
}  // namespace

std::string MarkdownTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                          MarkdownAlignment alignment) {
  std::string text = Line(header) + "|";
  for (size_t i = 0; i < header.size(); ++i) text += i == 0 || alignment == MarkdownAlignment::kLeft ? "---|" : "---:|";
  text += "\n";
  for (size_t r = 0; r < rows.size(); ++r) {
    GOMBF_CHECK(rows[r].size() == header.size(), "Markdown table: row {} has {} cells, the header {} ('{}')", r + 1,
                rows[r].size(), header.size(), header.empty() ? std::string() : header.front());
    text += Line(rows[r]);
  }
  return text;
}

std::string FormatValue(double value, int decimals) {
  if (std::isnan(value)) return "–";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return fmt::format("{:.{}f}", value, decimals);
}

}  // namespace gombf
