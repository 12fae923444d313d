#include "gombf/io/plot.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "error_message.h"
#include "gombf/io/image_io.h"
#include "test_support.h"

namespace gombf {
namespace {

TEST(Plot, WritesLineAndBarPngs) {
  const auto dir = testing::ScratchDir("plot_png");
  LinePlot lines{.title = "Convergence (it's a test)", .x_label = "stage", .y_label = "error"};
  for (int s = 0; s < 3; ++s) {
    PlotSeries series{.name = "start_" + std::to_string(s), .x = {}, .y = {}};
    for (int t = 0; t <= 10; ++t) {
      series.x.push_back(t);
      series.y.push_back(t == 5 && s == 1 ? NAN : 0.2 * std::exp(-0.3 * t) + 0.01 * s);
    }
    lines.series.push_back(series);
  }
  lines.markers = true;
  lines.integer_x_ticks = true;
  WriteLinePlot(dir / "lines.png", lines);
  const cv::Mat line_image = ReadImage(dir / "lines.png");
  EXPECT_EQ(line_image.cols, 900);
  EXPECT_EQ(line_image.rows, 600);
  // Not a blank canvas: the curves and axes leave many non-white pixels.
  cv::Mat gray;
  cv::cvtColor(line_image, gray, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(gray < 200), 2000);

  BarPlot bars{.title = "Per video", .y_label = "mean error"};
  bars.categories = {"001", "002 \"quoted\"", "003 with space"};
  bars.series = {{"method A", {0.03, 0.05, INFINITY}}, {"method B", {0.04, 0.02, 0.09}}};
  bars.reference_y = 0.08;
  bars.reference_label = "failure threshold 0.08";
  WriteBarPlot(dir / "sub" / "bars.png", bars);
  EXPECT_EQ(ReadImage(dir / "sub" / "bars.png").cols, 1200);
  // No temporary files are left next to the plots.
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) files += entry.is_regular_file();
  EXPECT_EQ(files, 2);
}

TEST(Plot, BadInputAndMissingGnuplotAreClearErrors) {
  const auto dir = testing::ScratchDir("plot_errors");
  LinePlot plot{.title = "t"};
  EXPECT_NE(testing::ErrorMessageOf([&] { WriteLinePlot(dir / "a.png", plot); }).find("has no series"),
            std::string::npos);
  plot.series = {{"s", {1, 2}, {1}}};
  EXPECT_NE(testing::ErrorMessageOf([&] { WriteLinePlot(dir / "a.png", plot); }).find("2 x values and 1 y values"),
            std::string::npos);
  const std::string saved = std::getenv("PATH");
  setenv("PATH", dir.c_str(), 1);
  const std::string missing = testing::ErrorMessageOf([&] { FindGnuplot(); });
  setenv("PATH", saved.c_str(), 1);
  EXPECT_EQ(missing, "gnuplot not found on PATH: plots need it (Debian package gnuplot-nox)");
  const std::string rejected = testing::ErrorMessageOf([] { RunGnuplot("this is not gnuplot\n", "test script"); });
  EXPECT_NE(rejected.find("test script: gnuplot failed"), std::string::npos) << rejected;
}

}  // namespace
}  // namespace gombf
