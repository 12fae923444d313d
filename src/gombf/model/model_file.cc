#include "gombf/model/model_file.h"

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"

// GCC 12 reports a false -Wstringop-overflow inside the inlined vector insert of ByteWriter::Put.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wstringop-overflow"
#endif

namespace gombf {

// Sections of a version-2 .gfm (all little-endian; matrices are u64 rows, u64 cols, column-major data):
//   META  string source_description; u32 vertices, identities, expressions, triangles, uvs (a summary
//         that `gombf model info` and loaders cross-check against the arrays)
//   NEUT  float32 matrix 3×V, neutral vertices (cm)
//   IDBS  float32 matrix 3V×m_id, identity deltas
//   EXBS  float32 matrix 3V×m_exp, expression deltas
//   IDSD  float32 array m_id, identity standard deviations
//   EXNM  u64 count, then count strings (u64 length + bytes): expression names
//   TRIS  int32 matrix 3×T, triangle vertex ids
//   UVCO  float32 matrix 2×U, texture coordinates
//   TRUV  int32 matrix 3×T (or 3×0), per-triangle UV ids
//   PART  u64 count, then per part: string name, i32 first_vertex, i32 vertex_count
//   LMKS  int32 array of 68 landmark vertex ids (iBUG order)
//   CNTR  u64 count, then per line: i32 landmark, int32 array vertex ids
//   FPRT  u64 FaceModel::Fingerprint() (version 2; absent in version 1)
namespace {

constexpr char kMeta[] = "META", kNeutral[] = "NEUT", kIdentity[] = "IDBS", kExpression[] = "EXBS", kStddev[] = "IDSD",
               kNames[] = "EXNM", kTriangles[] = "TRIS", kUvs[] = "UVCO", kTriangleUvs[] = "TRUV", kParts[] = "PART",
               kLandmarks[] = "LMKS", kContour[] = "CNTR", kFingerprint[] = "FPRT";

}  // namespace

std::vector<uint8_t> EncodeFaceModel(const FaceModel& model) {
  model.Validate();
  Container container;
  container.magic = kFaceModelMagic;
  container.version = kFaceModelVersion;
  {
    ByteWriter w;
    w.PutString(model.source_description);
    for (int count : {model.num_vertices(), model.num_identities(), model.num_expressions(), model.num_triangles(),
                      static_cast<int>(model.uvs.cols())})
      w.Put<uint32_t>(count);
    container.sections.push_back(MakeSection(kMeta, std::move(w)));
  }
  auto matrix_section = [&](const char* tag, const auto& matrix) {
    ByteWriter w;
    w.PutMatrix(matrix);
    container.sections.push_back(MakeSection(tag, std::move(w)));
  };
  matrix_section(kNeutral, model.neutral_vertices);
  matrix_section(kIdentity, model.identity_basis);
  matrix_section(kExpression, model.expression_basis);
  {
    ByteWriter w;
    w.PutArray(std::span<const float>(model.identity_stddev.data(), model.identity_stddev.size()));
    container.sections.push_back(MakeSection(kStddev, std::move(w)));
  }
  {
    ByteWriter w;
    w.Put<uint64_t>(model.expression_names.size());
    for (const auto& name : model.expression_names) w.PutString(name);
    container.sections.push_back(MakeSection(kNames, std::move(w)));
  }
  matrix_section(kTriangles, model.triangles);
  matrix_section(kUvs, model.uvs);
  matrix_section(kTriangleUvs, model.triangle_uvs);
  {
    ByteWriter w;
    w.Put<uint64_t>(model.parts.size());
    for (const auto& part : model.parts) {
      w.PutString(part.name);
      w.Put<int32_t>(part.first_vertex);
      w.Put<int32_t>(part.vertex_count);
    }
    container.sections.push_back(MakeSection(kParts, std::move(w)));
  }
  {
    ByteWriter w;
    w.PutArray(std::span<const int>(model.landmark_vertex_ids));
    container.sections.push_back(MakeSection(kLandmarks, std::move(w)));
  }
  {
    ByteWriter w;
    w.Put<uint64_t>(model.contour_lines.size());
    for (const auto& line : model.contour_lines) {
      w.Put<int32_t>(line.landmark);
      w.PutVector(line.vertex_ids);
    }
    container.sections.push_back(MakeSection(kContour, std::move(w)));
  }
  {
    ByteWriter w;
    w.Put<uint64_t>(model.Fingerprint());
    container.sections.push_back(MakeSection(kFingerprint, std::move(w)));
  }
  return EncodeContainer(container);
}

FaceModel DecodeFaceModel(std::span<const uint8_t> bytes, const std::string& name, uint64_t* fingerprint) {
  const ContainerView container = DecodeContainerView(bytes, kFaceModelMagic, 1, kFaceModelVersion, name);
  FaceModel model;
  uint32_t counts[5];
  {
    ByteReader r = container.SectionReader(kMeta, name);
    model.source_description = r.GetString();
    for (auto& count : counts) count = r.Get<uint32_t>();
    r.ExpectEnd();
  }
  const int64_t V = counts[0], m_id = counts[1], m_exp = counts[2], T = counts[3], U = counts[4];
  auto read_matrix = [&](const char* tag, auto scalar, int64_t rows, int64_t cols, std::string_view what) {
    ByteReader r = container.SectionReader(tag, name);
    auto matrix = r.template GetMatrix<decltype(scalar)>(rows, cols, what);
    r.ExpectEnd();
    return matrix;
  };
  model.neutral_vertices = read_matrix(kNeutral, float(), 3, V, "the neutral mesh");
  model.identity_basis = read_matrix(kIdentity, float(), 3 * V, m_id, "the identity basis");
  model.expression_basis = read_matrix(kExpression, float(), 3 * V, m_exp, "the expression basis");
  {
    ByteReader r = container.SectionReader(kStddev, name);
    const auto stddev = r.GetVector<float>();
    r.ExpectEnd();
    model.identity_stddev = Eigen::Map<const Eigen::VectorXf>(stddev.data(), stddev.size());
  }
  {
    ByteReader r = container.SectionReader(kNames, name);
    const uint64_t count = r.Get<uint64_t>();
    GOMBF_CHECK(count == static_cast<uint64_t>(m_exp), "{}: {} expression names for {} expressions", name, count,
                m_exp);
    for (uint64_t i = 0; i < count; ++i) model.expression_names.push_back(r.GetString());
    r.ExpectEnd();
  }
  model.triangles = read_matrix(kTriangles, int32_t(), 3, T, "the triangles");
  model.uvs = read_matrix(kUvs, float(), 2, U, "the texture coordinates");
  model.triangle_uvs = read_matrix(kTriangleUvs, int32_t(), 3, -1, "the triangle texture ids");
  {
    ByteReader r = container.SectionReader(kParts, name);
    const uint64_t count = r.Get<uint64_t>();
    GOMBF_CHECK(count <= r.Remaining(), "{}: corrupt part count {}", name, count);
    for (uint64_t i = 0; i < count; ++i) {
      MeshPart part;
      part.name = r.GetString();
      part.first_vertex = r.Get<int32_t>();
      part.vertex_count = r.Get<int32_t>();
      GOMBF_CHECK(part.first_vertex >= 0 && part.vertex_count >= 0 && part.first_vertex <= V - part.vertex_count,
                  "{}: part \"{}\" spans vertices [{}, {}+{}) outside the {} vertices", name, part.name,
                  part.first_vertex, part.first_vertex, part.vertex_count, V);
      model.parts.push_back(std::move(part));
    }
    r.ExpectEnd();
  }
  {
    ByteReader r = container.SectionReader(kLandmarks, name);
    const auto ids = r.GetVector<int32_t>();
    r.ExpectEnd();
    GOMBF_CHECK(ids.size() == kNumLandmarks, "{}: {} landmark ids, expected {}", name, ids.size(), kNumLandmarks);
    std::copy(ids.begin(), ids.end(), model.landmark_vertex_ids.begin());
  }
  {
    ByteReader r = container.SectionReader(kContour, name);
    const uint64_t count = r.Get<uint64_t>();
    GOMBF_CHECK(count <= kNumJawLandmarks, "{}: {} contour lines, at most {} expected", name, count, kNumJawLandmarks);
    for (uint64_t i = 0; i < count; ++i) {
      ContourLine line;
      line.landmark = r.Get<int32_t>();
      line.vertex_ids = r.GetVector<int32_t>();
      model.contour_lines.push_back(std::move(line));
    }
    r.ExpectEnd();
  }
  try {
    model.Validate();
  } catch (const Error& e) {
    Fail("{}: {}", name, e.what());
  }
  if (container.version >= 2) {
    ByteReader r = container.SectionReader(kFingerprint, name);
    const uint64_t stored = r.Get<uint64_t>();
    r.ExpectEnd();
    if (fingerprint) *fingerprint = stored;
  } else if (fingerprint) {
    *fingerprint = model.Fingerprint();
  }
  return model;
}

void WriteFaceModel(const std::filesystem::path& path, const FaceModel& model) {
  const std::vector<uint8_t> bytes = EncodeFaceModel(model);
  WriteFileAtomically(path, bytes);
}

FaceModel ReadFaceModel(const std::filesystem::path& path, uint64_t* fingerprint) {
  CheckReadableFile(path, "face model file");
  const MappedFile file(path);
  return DecodeFaceModel(file.bytes(), path.string(), fingerprint);
}

}  // namespace gombf
