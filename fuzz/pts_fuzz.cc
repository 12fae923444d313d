// libFuzzer target for the iBUG .pts parser: any input must either parse to 68 finite points or fail
// with gombf::Error — never crash, hang or read out of bounds. A parsed result must survive a
// format/parse round trip unchanged.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "gombf/core/error.h"
#include "gombf/io/pts.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  gombf::Landmarks2D points;
  try {
    points = gombf::ParsePts(text, "fuzz");
  } catch (const gombf::Error&) {
    return 0;
  }
  if (!points.allFinite()) std::abort();
  for (gombf::PtsStyle style : {gombf::PtsStyle::kWithHeader, gombf::PtsStyle::kBare})
    if (gombf::ParsePts(gombf::FormatPts(points, style), "round trip") != points) std::abort();
  return 0;
}
