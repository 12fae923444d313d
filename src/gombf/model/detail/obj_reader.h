// A small, fast Wavefront OBJ reader for the ICT-FaceKit meshes: positions, texture coordinates and
// polygons (split into triangle fans). Files may be plain .obj or xz-compressed .obj.xz (decompressed
// in memory). Internal to the model layer.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace gombf::detail {

struct ObjMesh {
  std::vector<float> positions;        // 3 per vertex
  std::vector<float> uvs;              // 2 per texture coordinate
  std::vector<int> triangle_vertices;  // 3 per triangle, 0-based
  std::vector<int> triangle_uvs;       // 3 per triangle, 0-based; empty if the faces carry no UVs
  int num_vertices() const { return static_cast<int>(positions.size() / 3); }
  int num_triangles() const { return static_cast<int>(triangle_vertices.size() / 3); }
};

// The whole file as text; `.xz` files are decompressed. Errors name the file.
std::string ReadMaybeXzFile(const std::filesystem::path& path);

// Parses OBJ text. With `positions_only`, `vt` and `f` lines are skipped (shape files share the
// neutral mesh's topology). Errors are gombf::Error "name:line: reason".
ObjMesh ParseObj(std::string_view text, const std::string& name_for_errors, bool positions_only);

}  // namespace gombf::detail
