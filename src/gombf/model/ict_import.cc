#include "gombf/model/ict_import.h"

#include <nlohmann/json.hpp>
#include <omp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <set>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/core/stopwatch.h"
#include "gombf/core/thread_count.h"
#include "gombf/model/detail/contour_lines.h"
#include "gombf/model/detail/obj_reader.h"

namespace gombf {

namespace {

// The ICT-FaceKit light topology (its README's geometry table): name, first vertex, vertex count.
struct IctGeometry {
  const char* name;
  int first_vertex;
  int vertex_count;
};
constexpr int kIctVertexCount = 26719;
constexpr std::array<IctGeometry, 17> kIctGeometries = {{
    {"Face", 0, 9409},
    {"Head and Neck", 9409, 1839},
    {"Mouth socket", 11248, 2046},
    {"Eye socket left", 13294, 384},
    {"Eye socket right", 13678, 384},
    {"Gums and tongue", 14062, 2977},
    {"Teeth", 17039, 4412},
    {"Eyeball left", 21451, 1570},
    {"Eyeball right", 23021, 1570},
    {"Lacrimal fluid left", 24591, 204},
    {"Lacrimal fluid right", 24795, 204},
    {"Eye blend left", 24999, 24},
    {"Eye blend right", 25023, 24},
    {"Eye occlusion left", 25047, 152},
    {"Eye occlusion right", 25199, 152},
    {"Eyelashes left", 25351, 684},
    {"Eyelashes right", 26035, 684},
}};
constexpr int kIctIdentityFiles = 100;

const IctGeometry* FindGeometry(const std::string& name) {
  for (const auto& geometry : kIctGeometries)
    if (name == geometry.name) return &geometry;
  return nullptr;
}

std::string KnownGeometryNames() {
  std::string names;
  for (const auto& geometry : kIctGeometries)
    names += fmt::format("{}\"{}\"", names.empty() ? "" : ", ", geometry.name);
  return names;
}

std::filesystem::path ResolveModelDir(const std::filesystem::path& dir) {
  GOMBF_CHECK(std::filesystem::exists(dir), "{}: ICT-FaceKit directory does not exist", dir.string());
  GOMBF_CHECK(std::filesystem::is_directory(dir),
              "{}: not a directory (expected the ICT-FaceKit root or its FaceXModel/)", dir.string());
  if (std::filesystem::is_directory(dir / "FaceXModel")) return dir / "FaceXModel";
  return dir;
}

// name.obj, else name.obj.xz.
std::filesystem::path FindObj(const std::filesystem::path& model_dir, const std::string& name) {
  const auto plain = model_dir / (name + ".obj");
  if (std::filesystem::is_regular_file(plain)) return plain;
  const auto xz = model_dir / (name + ".obj.xz");
  if (std::filesystem::is_regular_file(xz)) return xz;
  Fail("{}: missing {}.obj (or {}.obj.xz)", model_dir.string(), name, name);
}

struct VertexIndices {
  std::vector<std::string> expressions;
  std::array<int, kNumLandmarks> landmarks{};
};

VertexIndices ReadVertexIndices(const std::filesystem::path& path) {
  GOMBF_CHECK(std::filesystem::is_regular_file(path), "{}: file does not exist (the ICT landmark and expression list)",
              path.string());
  VertexIndices result;
  try {
    const std::vector<uint8_t> bytes = ReadFileBytes(path);
    const auto json = nlohmann::json::parse(bytes.begin(), bytes.end());
    GOMBF_CHECK(json.contains("expressions") && json["expressions"].is_array(), "{}: no \"expressions\" array",
                path.string());
    result.expressions = json["expressions"].get<std::vector<std::string>>();
    GOMBF_CHECK(!result.expressions.empty(), "{}: \"expressions\" is empty", path.string());
    std::set<std::string> unique(result.expressions.begin(), result.expressions.end());
    GOMBF_CHECK(unique.size() == result.expressions.size(), "{}: \"expressions\" lists a name twice", path.string());
    // The names become file names: keep them to plain identifiers (no paths).
    for (const auto& name : result.expressions)
      GOMBF_CHECK(
          !name.empty() && std::all_of(name.begin(), name.end(),
                                       [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }),
          "{}: expression name \"{}\" is not a plain identifier", path.string(), name);
    GOMBF_CHECK(json.contains("idx_to_landmark_verts") && json["idx_to_landmark_verts"].is_array(),
                "{}: no \"idx_to_landmark_verts\" array", path.string());
    const auto landmarks = json["idx_to_landmark_verts"].get<std::vector<int>>();
    GOMBF_CHECK(landmarks.size() == kNumLandmarks, "{}: \"idx_to_landmark_verts\" has {} ids, expected {}",
                path.string(), landmarks.size(), kNumLandmarks);
    std::copy(landmarks.begin(), landmarks.end(), result.landmarks.begin());
  } catch (const nlohmann::json::exception& e) {
    Fail("{}: {}", path.string(), e.what());
  }
  return result;
}

}  // namespace

void IctImportOptions::Validate() const {
  std::set<std::string> seen;
  for (const auto& part : parts) {
    GOMBF_CHECK(FindGeometry(part) != nullptr, "ICT import: unknown part \"{}\" (known: {})", part,
                KnownGeometryNames());
    GOMBF_CHECK(seen.insert(part).second, "ICT import: part \"{}\" is listed twice", part);
  }
  GOMBF_CHECK(max_identities >= 0 && max_identities <= kIctIdentityFiles,
              "ICT import: identities must be in [0, {}], got {}", kIctIdentityFiles, max_identities);
  GOMBF_CHECK(threads >= 0, "ICT import: threads must be >= 0, got {}", threads);
}

FaceModel ImportIctModel(const std::filesystem::path& dir, const IctImportOptions& options) {
  const Stopwatch clock;
  options.Validate();
  const std::filesystem::path model_dir = ResolveModelDir(dir);
  const VertexIndices indices = ReadVertexIndices(model_dir / "vertex_indices.json");

  // Every input file, checked for presence before any parsing: neutral, identities, expressions.
  const std::filesystem::path neutral_path = FindObj(model_dir, "generic_neutral_mesh");
  std::vector<std::filesystem::path> shape_paths;
  for (int i = 0; i < options.max_identities; ++i)
    shape_paths.push_back(FindObj(model_dir, fmt::format("identity{:03d}", i)));
  for (const auto& name : indices.expressions) shape_paths.push_back(FindObj(model_dir, name));

  const detail::ObjMesh neutral =
      detail::ParseObj(detail::ReadMaybeXzFile(neutral_path), neutral_path.string(), /*positions_only=*/false);
  GOMBF_CHECK(neutral.num_vertices() == kIctVertexCount,
              "{}: {} vertices, but the ICT-FaceKit light topology has {} (truncated or a different model?)",
              neutral_path.string(), neutral.num_vertices(), kIctVertexCount);
  GOMBF_CHECK(neutral.num_triangles() > 0, "{}: no faces", neutral_path.string());
  GOMBF_CHECK(!neutral.triangle_uvs.empty(), "{}: faces have no texture coordinates", neutral_path.string());

  // Kept vertices: the chosen parts (Face always), renumbered in source order.
  std::vector<const IctGeometry*> kept_geometries = {FindGeometry("Face")};
  for (const auto& part : options.parts)
    if (part != "Face") kept_geometries.push_back(FindGeometry(part));
  std::sort(kept_geometries.begin(), kept_geometries.end(),
            [](const IctGeometry* a, const IctGeometry* b) { return a->first_vertex < b->first_vertex; });
  std::vector<int> new_id(kIctVertexCount, -1);
  std::vector<int> source_id;
  FaceModel model;
  for (const IctGeometry* geometry : kept_geometries) {
    model.parts.push_back({geometry->name, static_cast<int>(source_id.size()), geometry->vertex_count});
    for (int v = geometry->first_vertex; v < geometry->first_vertex + geometry->vertex_count; ++v) {
      new_id[v] = static_cast<int>(source_id.size());
      source_id.push_back(v);
    }
  }
  const int V = static_cast<int>(source_id.size());

  model.neutral_vertices.resize(3, V);
  for (int v = 0; v < V; ++v)
    for (int k = 0; k < 3; ++k) model.neutral_vertices(k, v) = neutral.positions[3 * source_id[v] + k];

  // Triangles that touch a dropped vertex go; UVs are kept whole (the texture layout is shared).
  std::vector<int> kept_triangles;
  for (int t = 0; t < neutral.num_triangles(); ++t) {
    bool keep = true;
    for (int k = 0; k < 3; ++k) keep = keep && new_id[neutral.triangle_vertices[3 * t + k]] >= 0;
    if (keep) kept_triangles.push_back(t);
  }
  const int T = static_cast<int>(kept_triangles.size());
  model.triangles.resize(3, T);
  model.triangle_uvs.resize(3, T);
  for (int i = 0; i < T; ++i)
    for (int k = 0; k < 3; ++k) {
      model.triangles(k, i) = new_id[neutral.triangle_vertices[3 * kept_triangles[i] + k]];
      model.triangle_uvs(k, i) = neutral.triangle_uvs[3 * kept_triangles[i] + k];
    }
  model.uvs = Eigen::Map<const Eigen::Matrix2Xf>(neutral.uvs.data(), 2, neutral.uvs.size() / 2);

  // Shape deltas, one file per column, parsed in parallel; the first failure (in file order) is reported.
  const int m_id = options.max_identities;
  const int m_exp = static_cast<int>(indices.expressions.size());
  model.identity_basis.resize(3 * V, m_id);
  model.expression_basis.resize(3 * V, m_exp);
  std::vector<std::string> errors(shape_paths.size());
  const int threads = ResolveThreadCount(options.threads);
  Progress progress("ICT import", shape_paths.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (size_t f = 0; f < shape_paths.size(); ++f) {
    try {
      const std::string name = shape_paths[f].string();
      const detail::ObjMesh shape = detail::ParseObj(detail::ReadMaybeXzFile(shape_paths[f]), name, true);
      GOMBF_CHECK(shape.num_vertices() == kIctVertexCount,
                  "{}: {} vertices, but the neutral mesh has {} (truncated or a different topology?)", name,
                  shape.num_vertices(), kIctVertexCount);
      float* column =
          static_cast<int>(f) < m_id ? model.identity_basis.col(f).data() : model.expression_basis.col(f - m_id).data();
      for (int v = 0; v < V; ++v)
        for (int k = 0; k < 3; ++k)
          column[3 * v + k] = shape.positions[3 * source_id[v] + k] - neutral.positions[3 * source_id[v] + k];
    } catch (const std::exception& e) {
      errors[f] = e.what();
    }
    progress.Advance();
  }
  progress.Finish();
  for (const auto& error : errors)
    if (!error.empty()) throw Error(error);

  model.identity_stddev = Eigen::VectorXf::Ones(m_id);
  model.expression_names = indices.expressions;
  for (int i = 0; i < kNumLandmarks; ++i) {
    const int source = indices.landmarks[i];
    GOMBF_CHECK(source >= 0 && source < kIctVertexCount && new_id[source] >= 0,
                "{}: landmark {} is vertex {}, which is not in the kept parts",
                (model_dir / "vertex_indices.json").string(), i + 1, source);
    model.landmark_vertex_ids[i] = new_id[source];
  }
  model.contour_lines = detail::ComputeContourLines(model);
  std::string part_names;
  for (const auto& part : model.parts) part_names += (part_names.empty() ? "" : ", ") + part.name;
  model.source_description =
      fmt::format("ICT-FaceKit light model from {}; parts: {}; {} identities, {} expressions",
                  std::filesystem::absolute(model_dir).lexically_normal().string(), part_names, m_id, m_exp);
  model.Validate();
  spdlog::debug("ICT import: {} files in {:.2f} s", shape_paths.size() + 1, clock.WallSeconds());
  return model;
}

}  // namespace gombf
