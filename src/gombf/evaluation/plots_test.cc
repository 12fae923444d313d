#include "gombf/evaluation/plots.h"

#include <gtest/gtest.h>

#include "error_message.h"
#include "gombf/io/image_io.h"
#include "test_support.h"

namespace gombf {
namespace {

TEST(EvaluationPlots, CedPerVideoAndConvergencePngs) {
  const auto dir = testing::ScratchDir("evaluation_plots");
  const double inf = std::numeric_limits<double>::infinity();
  PlotCed(dir / "ced.png", {{"good", {0.01, 0.02, 0.03, 0.04}}, {"bad", {0.05, 0.07, 0.09, inf}}}, "CED");
  PlotPerVideo(dir / "per_video.png", {"001", "002"}, {"good", "bad"}, {{0.02, 0.03}, {0.07, 0.1}}, "Per video",
               "mean error");
  PlotConvergence(
      dir / "convergence.png",
      {{"train", {0, 1, 2, 3}, {0.2, 0.1, 0.06, 0.05}}, {"validation", {0, 1, 2, 3}, {0.2, 0.12, 0.08, 0.075}}},
      "Cascade");
  for (const char* file : {"ced.png", "per_video.png", "convergence.png"}) EXPECT_FALSE(ReadImage(dir / file).empty());
  EXPECT_NE(testing::ErrorMessageOf([&] {
              PlotPerVideo(dir / "x.png", {"1"}, {"a", "b"}, {{0.1}}, "t", "y");
            }).find("2 method names for 1 value rows"),
            std::string::npos);
}

}  // namespace
}  // namespace gombf
