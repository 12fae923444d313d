#include "gombf/core/markdown_table.h"

#include <gtest/gtest.h>

#include <limits>

#include "error_message.h"

namespace gombf {
namespace {

TEST(MarkdownTable, FiguresRightAlignsEveryColumnButTheFirst) {
  EXPECT_EQ(MarkdownTable({"model", "mean", "AUC"}, {{"GoMBF", "0.0310", "0.612"}, {"ESR", "–", ""}}),
            "| model | mean | AUC |\n|---|---:|---:|\n| GoMBF | 0.0310 | 0.612 |\n| ESR | – |  |\n");
}

TEST(MarkdownTable, LeftAlignsEveryColumnWhenAsked) {
  EXPECT_EQ(MarkdownTable({"video", "frames"}, {{"a", "3"}}, MarkdownAlignment::kLeft),
            "| video | frames |\n|---|---|\n| a | 3 |\n");
  EXPECT_EQ(MarkdownTable({"video", "frames"}, {}, MarkdownAlignment::kLeft), "| video | frames |\n|---|---|\n");
}

TEST(MarkdownTable, RefusesARowWithAnotherNumberOfCells) {
  EXPECT_EQ(testing::ErrorMessageOf([] {
              MarkdownTable({"video", "frames"}, {{"a", "3"}, {"b"}});
            }),
            "Markdown table: row 2 has 1 cells, the header 2 ('video')");
}

TEST(FormatValue, FixedDecimalsDashForNanAndInfinities) {
  EXPECT_EQ(FormatValue(0.03104), "0.0310");
  EXPECT_EQ(FormatValue(2.5, 1), "2.5");
  EXPECT_EQ(FormatValue(12.6, 0), "13");
  EXPECT_EQ(FormatValue(std::numeric_limits<double>::quiet_NaN()), "–");
  EXPECT_EQ(FormatValue(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(FormatValue(-std::numeric_limits<double>::infinity()), "-inf");
}

}  // namespace
}  // namespace gombf
