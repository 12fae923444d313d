#include "gombf/io/pts.h"

#include <gtest/gtest.h>

#include "gombf/core/random.h"
#include "error_message.h"
#include "test_support.h"

namespace gombf {
namespace {

Landmarks2D RandomPoints(uint64_t seed) {
  Rng rng(seed);
  Landmarks2D points = Landmarks2D::NullaryExpr([&] { return UniformDouble(rng, 0, 1000); });
  points(0, 0) = 96.0;       // integral
  points(1, 0) = 130.081;    // 300VW's three decimals
  points(0, 1) = 1.0 / 3.0;  // needs all 17 digits
  points(1, 1) = -0.5;       // outside the image is allowed (occluded points)
  return points;
}

// 68 "x y" lines, as in a bare file.
std::string Body(int count, const std::string& line_end = "\n") {
  std::string text;
  for (int i = 0; i < count; ++i) text += std::to_string(10 + i) + ".5 " + std::to_string(20 + i) + line_end;
  return text;
}

TEST(Pts, RoundTripIsExactInBothStyles) {
  const auto dir = testing::ScratchDir("pts_round_trip");
  const Landmarks2D points = RandomPoints(3);
  for (PtsStyle style : {PtsStyle::kWithHeader, PtsStyle::kBare}) {
    const auto path = dir / (style == PtsStyle::kBare ? "bare.pts" : "header.pts");
    WritePts(path, points, style);
    EXPECT_EQ(ReadPts(path), points);
  }
  const std::string header = FormatPts(points);
  EXPECT_EQ(header.substr(0, 25), "version: 1\nn_points: 68\n{");
  EXPECT_EQ(header.substr(header.size() - 2), "}\n");
  EXPECT_NE(header.find("\n96 130.081\n"), std::string::npos);
  EXPECT_EQ(FormatPts(points, PtsStyle::kBare).find("version"), std::string::npos);
}

TEST(Pts, AcceptsCrlfBlankLinesAndBareFiles) {
  const std::string crlf = "version: 1\r\nn_points:  68\r\n{\r\n" + Body(68, "\r\n") + "}\r\n\r\n";
  const Landmarks2D a = ParsePts(crlf, "crlf");
  EXPECT_EQ(a(0, 0), 10.5);
  EXPECT_EQ(a(1, 67), 87.0);
  EXPECT_EQ(ParsePts("\n" + Body(68) + "\n", "bare"), a);
  EXPECT_EQ(ParsePts("{\n" + Body(68) + "}", "braces only"), a);
}

TEST(Pts, ValuesAreKeptRaw) {
  // The 1-based Matlab pixel convention is not converted: what the file says is what gombf sees.
  const Landmarks2D points = ParsePts(Body(68), "raw");
  EXPECT_EQ(points(0, 3), 13.5);
  EXPECT_EQ(points(1, 3), 23.0);
}

TEST(Pts, ErrorsNameFileLineExpectedAndFound) {
  const std::string header = "version: 1\nn_points: 68\n{\n";
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts(header + Body(67) + "}\n", "short.pts"); }),
            "short.pts:71: expected 68 points, found 67 before '}'");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts("version: 1\nn_points: 49\n{\n" + Body(49) + "}\n", "49.pts"); }),
            "49.pts:2: expected 68 points (iBUG 68-point markup), found n_points: 49");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts(header + Body(68), "open.pts"); }),
            "open.pts:72: missing closing '}' after 68 points");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts(header + Body(69) + "}\n", "long.pts"); }),
            "long.pts:72: expected 68 points, found more (expected '}', found '78.5 88')");
  std::string bad = header + Body(68) + "}\n";
  bad.replace(bad.find("15.5 25"), 7, "15.5 abc");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts(bad, "word.pts"); }),
            "word.pts:9: point 6: expected two finite numbers 'x y', found '15.5 abc'");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts(header + "1 2 3\n", "three.pts"); }),
            "three.pts:4: point 1: expected two finite numbers 'x y', found '1 2 3'");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts(header + "nan 2\n", "nan.pts"); }),
            "nan.pts:4: point 1: expected two finite numbers 'x y', found 'nan 2'");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts("version: 1\nn_points: 68\n" + Body(68), "nobrace.pts"); }),
            "nobrace.pts:3: expected '{' after the n_points line, found '10.5 20'");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts("version: 2\nn_points: 68\n{\n" + Body(68) + "}\n", "v2.pts"); }),
            "v2.pts:1: expected 'version: 1', found 'version: 2'");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts("", "empty.pts"); }),
            "empty.pts: empty .pts file: expected 68 points");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts(Body(68) + "trailing words\n", "tail.pts"); }),
            "tail.pts:69: unexpected text after the points: 'trailing words'");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ParsePts(Body(10), "bare10.pts"); }),
            "bare10.pts:11: expected 68 points, found 10 (file ends early)");
  EXPECT_EQ(testing::ErrorMessageOf([] { ReadPts("/nonexistent/a.pts"); }),
            "/nonexistent/a.pts: .pts file does not exist");
}

TEST(Pts, ReadsThe300VWSample) {
  GOMBF_REQUIRE_SHARED(dir, "data/300vw-sample/001/annot");
  const Landmarks2D points = ReadPts(dir / "000006.pts");
  // First and last lines of the file (checked with a text viewer).
  EXPECT_EQ(points(0, 0), 743.224);
  EXPECT_EQ(points(1, 0), 197.764);
  EXPECT_EQ(points(0, 67), 790.094);
  EXPECT_EQ(points(1, 67), 256.132);
  // Video 401 writes "version: 1.0".
  EXPECT_NO_THROW(ReadPts(dir.parent_path().parent_path() / "401" / "annot" / "000731.pts"));
}

}  // namespace
}  // namespace gombf
