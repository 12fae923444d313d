// iBUG .pts landmark files (300-W, 300VW, HELEN, AFW, …).
//
//   version: 1
//   n_points: 68
//   {
//   x1 y1
//   …
//   x68 y68
//   }
//
// The header and braces are optional on read (a file of 68 "x y" lines is accepted too); CRLF line
// ends, blank lines and surrounding whitespace are accepted.
//
// Pixel origin: iBUG's tools come from Matlab, where the centre of the top-left pixel is (1,1).
// gombf does NOT convert: the values are returned exactly as the file has them and written back
// unchanged (shortest round-trip decimal form), because the 300VW/300-W evaluation compares raw
// coordinates and a ±1 shift would bias every error. The pixel origin therefore follows the file;
// an annotation and a prediction are comparable as long as both follow the same convention, which
// is the case for everything gombf reads and writes.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "gombf/core/landmarks.h"

namespace gombf {

// Parses .pts text; `name` (a file name or "memory") prefixes every error, with the 1-based line:
// "name:LINE: expected …, found …". Needs exactly kNumLandmarks finite points.
Landmarks2D ParsePts(std::string_view text, const std::string& name);
Landmarks2D ReadPts(const std::filesystem::path& path);

enum class PtsStyle { kWithHeader, kBare };
// Shortest decimal that reads back to the same double, one point per line, '\n' line ends.
std::string FormatPts(const Landmarks2D& points, PtsStyle style = PtsStyle::kWithHeader);
// Writes atomically; creates missing parent folders.
void WritePts(const std::filesystem::path& path, const Landmarks2D& points, PtsStyle style = PtsStyle::kWithHeader);

}  // namespace gombf
