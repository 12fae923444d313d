#include "gombf/model/detail/obj_reader.h"

#include <lzma.h>

#include <charconv>
#include <cstring>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"

namespace gombf::detail {

namespace {

std::string DecompressXz(const std::vector<uint8_t>& compressed, const std::string& name) {
  lzma_stream stream = LZMA_STREAM_INIT;
  GOMBF_CHECK(lzma_stream_decoder(&stream, UINT64_MAX, LZMA_CONCATENATED) == LZMA_OK,
              "{}: cannot initialise the xz decoder", name);
  std::string text;
  text.resize(std::max<size_t>(compressed.size() * 6, 1 << 16));
  stream.next_in = compressed.data();
  stream.avail_in = compressed.size();
  stream.next_out = reinterpret_cast<uint8_t*>(text.data());
  stream.avail_out = text.size();
  lzma_ret ret = LZMA_OK;
  while (true) {
    ret = lzma_code(&stream, LZMA_FINISH);
    if (ret != LZMA_OK) break;
    if (stream.avail_out == 0) {
      const size_t used = text.size();
      text.resize(used * 2);
      stream.next_out = reinterpret_cast<uint8_t*>(text.data()) + used;
      stream.avail_out = text.size() - used;
    }
  }
  const size_t produced = text.size() - stream.avail_out;
  lzma_end(&stream);
  if (ret != LZMA_STREAM_END) {
    const char* reason = ret == LZMA_BUF_ERROR      ? "truncated xz data"
                         : ret == LZMA_DATA_ERROR   ? "corrupt xz data"
                         : ret == LZMA_FORMAT_ERROR ? "not xz data"
                         : ret == LZMA_MEM_ERROR    ? "out of memory while decompressing"
                                                    : "xz decoder error";
    Fail("{}: {} (liblzma code {}) after {} decompressed bytes", name, reason, static_cast<int>(ret), produced);
  }
  text.resize(produced);
  return text;
}

bool IsSpace(char c) { return c == ' ' || c == '\t'; }

// Cursor over one line; every parse error reports the file and the 1-based line number.
struct LineParser {
  const char* p;
  const char* end;
  const std::string& name;
  size_t line;

  [[noreturn]] void Error(std::string_view reason) const { Fail("{}:{}: {}", name, line, reason); }
  void SkipSpaces() {
    while (p < end && IsSpace(*p)) ++p;
  }
  bool AtEnd() {
    SkipSpaces();
    return p >= end;
  }
  float Float(std::string_view what) {
    SkipSpaces();
    float value = 0;
    const auto [next, ec] = std::from_chars(p, end, value);
    if (ec != std::errc() || next == p) {
      if (p >= end) Error(fmt::format("line ends before the {}", what));
      Error(fmt::format("cannot read the {} from '{}'", what, std::string_view(p, std::min<size_t>(end - p, 20))));
    }
    if (next < end && !IsSpace(*next)) Error(fmt::format("unexpected character '{}' in the {}", *next, what));
    p = next;
    return value;
  }
  // A 1-based (or negative, relative) OBJ index resolved against `count` elements defined so far.
  int Index(int count, std::string_view what) {
    int value = 0;
    const auto [next, ec] = std::from_chars(p, end, value);
    if (ec != std::errc() || next == p) Error(fmt::format("cannot read a {} index", what));
    p = next;
    const int resolved = value < 0 ? count + value : value - 1;
    if (value == 0 || resolved < 0 || resolved >= count)
      Error(fmt::format("{} index {} is outside the {} defined so far", what, value, count));
    return resolved;
  }
};

}  // namespace

std::string ReadMaybeXzFile(const std::filesystem::path& path) {
  GOMBF_CHECK(std::filesystem::is_regular_file(path), "{}: file does not exist", path.string());
  std::vector<uint8_t> bytes = ReadFileBytes(path);
  if (path.extension() == ".xz") return DecompressXz(bytes, path.string());
  return std::string(bytes.begin(), bytes.end());
}

ObjMesh ParseObj(std::string_view text, const std::string& name, bool positions_only) {
  ObjMesh mesh;
  const char* p = text.data();
  const char* const end = text.data() + text.size();
  size_t line = 0;
  std::vector<int> polygon_vertices, polygon_uvs;
  while (p < end) {
    ++line;
    const char* line_end = static_cast<const char*>(std::memchr(p, '\n', end - p));
    if (!line_end) line_end = end;
    const char* content_end = line_end;
    if (content_end > p && content_end[-1] == '\r') --content_end;
    LineParser parser{p, content_end, name, line};
    p = line_end + 1;
    parser.SkipSpaces();
    if (parser.p >= content_end) continue;
    const char c0 = parser.p[0];
    const char c1 = parser.p + 1 < content_end ? parser.p[1] : ' ';
    if (c0 == 'v' && IsSpace(c1)) {
      parser.p += 1;
      for (int k = 0; k < 3; ++k)
        mesh.positions.push_back(parser.Float(k == 0 ? "x coordinate" : k == 1 ? "y coordinate" : "z coordinate"));
      // A fourth value (w or a colour) is allowed and ignored.
    } else if (positions_only) {
      continue;
    } else if (c0 == 'v' && c1 == 't') {
      parser.p += 2;
      mesh.uvs.push_back(parser.Float("u coordinate"));
      mesh.uvs.push_back(parser.Float("v coordinate"));
    } else if (c0 == 'f' && IsSpace(c1)) {
      parser.p += 1;
      polygon_vertices.clear();
      polygon_uvs.clear();
      const int vertex_count = mesh.num_vertices();
      const int uv_count = static_cast<int>(mesh.uvs.size() / 2);
      while (!parser.AtEnd()) {
        polygon_vertices.push_back(parser.Index(vertex_count, "vertex"));
        if (parser.p < content_end && *parser.p == '/') {
          ++parser.p;
          if (parser.p < content_end && *parser.p != '/' && !IsSpace(*parser.p))
            polygon_uvs.push_back(parser.Index(uv_count, "texture coordinate"));
          if (parser.p < content_end && *parser.p == '/') {
            ++parser.p;
            parser.Index(std::numeric_limits<int>::max(), "normal");  // normals are not kept
          }
        }
        if (parser.p < content_end && !IsSpace(*parser.p))
          parser.Error(fmt::format("unexpected character '{}' in a face", *parser.p));
      }
      if (polygon_vertices.size() < 3)
        parser.Error(fmt::format("a face needs at least 3 vertices, this one has {}", polygon_vertices.size()));
      const bool has_uvs = !polygon_uvs.empty();
      if (has_uvs && polygon_uvs.size() != polygon_vertices.size())
        parser.Error("some corners of this face have texture coordinates and some do not");
      if (mesh.num_triangles() > 0 && has_uvs != !mesh.triangle_uvs.empty())
        parser.Error("faces with and without texture coordinates are mixed");
      // Fan triangulation keeps the polygon's winding (quads become (0,1,2) and (0,2,3)).
      for (size_t k = 1; k + 1 < polygon_vertices.size(); ++k) {
        mesh.triangle_vertices.insert(mesh.triangle_vertices.end(),
                                      {polygon_vertices[0], polygon_vertices[k], polygon_vertices[k + 1]});
        if (has_uvs)
          mesh.triangle_uvs.insert(mesh.triangle_uvs.end(), {polygon_uvs[0], polygon_uvs[k], polygon_uvs[k + 1]});
      }
    }
    // Other statements (vn, o, g, s, usemtl, mtllib, comments) carry nothing the face model keeps.
  }
  return mesh;
}

}  // namespace gombf::detail
