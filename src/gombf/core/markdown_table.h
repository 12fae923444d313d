// The one way gombf writes a table into a Markdown report (the demo's and the experiments' report.md,
// `gombf eval`'s report.md, `gombf track-vs-dlib`'s comparison.md, `gombf eval-dlib`'s output), and
// the number format of its cells.
#pragma once

#include <string>
#include <vector>

namespace gombf {

// How the columns line up in a rendered table.
enum class MarkdownAlignment {
  kLeft,          // every column left-aligned: "|---|---|"
  kFiguresRight,  // the first column (what the row is) left, the figures after it right: "|---|---:|"
};

// "| a | b |\n|---|---:|\n| x | 1 |\n": the header line, the alignment line, one line per row. Every row
// has as many cells as the header (gombf::Error otherwise). Cells are written as given (no escaping).
std::string MarkdownTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                          MarkdownAlignment alignment = MarkdownAlignment::kFiguresRight);

// A figure for a table cell: `decimals` digits after the point, "–" for NaN, "inf" / "-inf" for ±infinity.
std::string FormatValue(double value, int decimals = 4);

}  // namespace gombf
