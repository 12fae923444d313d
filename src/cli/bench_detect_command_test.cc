// `gombf bench detect` end to end on a few shared faces: the timing's two clocks (one core's thread CPU
// time, or wall time with OpenCV on more threads) and the same detections either way.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "cli_run.h"
#include "test_support.h"

namespace gombf {
namespace {

namespace fs = std::filesystem;

nlohmann::json BenchDetect(const fs::path& faces, const fs::path& json, int opencv_threads) {
  const testing::CliResult run =
      testing::RunGombf(fmt::format("bench detect --faces {} --limit 3 --methods search --timing-faces 3 --angles 0 "
                                    "--timing-opencv-threads {} --json {}",
                                    faces.string(), opencv_threads, json.string()));
  EXPECT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find(opencv_threads > 1 ? "OpenCV on 2 threads (ms = median wall time"
                                               : "one thread (ms = median thread CPU"),
            std::string::npos)
      << run.output;
  std::ifstream in(json);
  return nlohmann::json::parse(in);
}

TEST(BenchDetectCommand, TimingOnOneCoreOrWithOpenCvThreadsFindsTheSameFaces) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const fs::path dir = testing::ScratchDir("bench_detect_clocks");
  const nlohmann::json one = BenchDetect(helen, dir / "one.json", 1);
  const nlohmann::json two = BenchDetect(helen, dir / "two.json", 2);
  EXPECT_EQ(one["timing_opencv_threads"], 1);
  EXPECT_EQ(two["timing_opencv_threads"], 2);
  ASSERT_TRUE(one["timing_640x480"].is_object() && !one["timing_640x480"].empty());
  for (const auto& [name, figures] : one["timing_640x480"].items()) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(two["timing_640x480"].contains(name));
    const auto& other = two["timing_640x480"][name];
    EXPECT_EQ(figures["clock"], "thread_cpu");
    EXPECT_EQ(other["clock"], "wall");
    // OpenCV's thread count changes the time, not what is found.
    EXPECT_EQ(figures["found"], other["found"]);
    EXPECT_EQ(figures["error_median"], other["error_median"]);
    EXPECT_GT(figures["ms_median"].get<double>(), 0);
    EXPECT_GT(other["ms_median"].get<double>(), 0);
  }
}

}  // namespace
}  // namespace gombf
