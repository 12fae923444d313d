#include "gombf/model/ict_import.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <functional>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/model/detail/obj_reader.h"
#include "error_message.h"
#include "model_fixture.h"

namespace gombf {
namespace {

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// A vertex_indices.json with one expression and 68 landmark ids.
std::string FakeVertexIndices() {
  std::string ids;
  for (int i = 0; i < kNumLandmarks; ++i) ids += (i ? ", " : "") + std::to_string(i);
  return "{\"expressions\": [\"jawOpen\"], \"idx_to_landmark_verts\": [" + ids + "]}";
}

// The ICT topology's vertex count, with one UV and one triangle.
std::string FakeObj(int vertices) {
  std::string text = "# fake\n";
  for (int v = 0; v < vertices; ++v) text += "v 0.5 1.25 -2\n";
  text += "vt 0 0\nf 1/1 2/1 3/1\n";
  return text;
}

TEST(IctImport, CountsAndParts) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  EXPECT_EQ(model.num_identities(), 100);
  EXPECT_EQ(model.num_expressions(), 53);
  EXPECT_EQ(model.identity_stddev, Eigen::VectorXf::Ones(100));
  // Default parts: Face, Mouth socket, Gums and tongue, Teeth, both eyeballs (README vertex counts).
  const std::vector<std::pair<std::string, int>> expected = {
      {"Face", 9409},  {"Mouth socket", 2046}, {"Gums and tongue", 2977},
      {"Teeth", 4412}, {"Eyeball left", 1570}, {"Eyeball right", 1570}};
  ASSERT_EQ(model.parts.size(), expected.size());
  int first = 0;
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(model.parts[i].name, expected[i].first);
    EXPECT_EQ(model.parts[i].vertex_count, expected[i].second);
    EXPECT_EQ(model.parts[i].first_vertex, first);
    first += expected[i].second;
  }
  EXPECT_EQ(model.num_vertices(), first);
  // The README's polygon counts of these parts: 9230 + 2082 + 2972 + 4490 + 2 x 1598 = 21970; quads
  // become two triangles, so the triangle count lies between 1x and 2x that.
  EXPECT_GT(model.num_triangles(), 21970);
  EXPECT_LE(model.num_triangles(), 2 * 21970);
  EXPECT_EQ(model.triangle_uvs.cols(), model.num_triangles());
  EXPECT_EQ(model.uvs.cols(), 28911);
  // ICT lays its parts out on UDIM tiles: u spans several unit tiles, v stays in [0, 1].
  EXPECT_GE(model.uvs.minCoeff(), 0.0f);
  EXPECT_LE(model.uvs.row(0).maxCoeff(), 10.0f);
  EXPECT_LE(model.uvs.row(1).maxCoeff(), 1.0f);
  EXPECT_EQ(model.expression_names.front(), "browDown_L");
  EXPECT_EQ(model.expression_names.back(), "noseSneer_R");
  EXPECT_GE(model.ExpressionIndex("jawOpen"), 0);
  EXPECT_EQ(model.ExpressionIndex("PupilDilate_L"), -1);  // not in vertex_indices.json's list
  ASSERT_EQ(model.contour_lines.size(), static_cast<size_t>(kNumJawLandmarks));
  for (int id : model.landmark_vertex_ids) EXPECT_EQ(model.PartOf(id)->name, "Face");
}

TEST(IctImport, LandmarksHaveTheDocumentedGeometry) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const auto& X = model.neutral_vertices;
  auto at = [&](int landmark) -> Eigen::Vector3f { return X.col(model.landmark_vertex_ids[landmark]); };
  EXPECT_NEAR((at(kRightEyeOuterCorner) - at(kLeftEyeOuterCorner)).norm(), 8.9, 0.1);
  // iBUG point 1 is on the subject's right: model −x. The nose tip is the frontmost landmark.
  EXPECT_LT(at(0).x(), -5.0f);
  EXPECT_GT(at(16).x(), 5.0f);
  for (int i = 0; i < kNumLandmarks; ++i) EXPECT_LE(at(i).z(), at(kNoseTip).z()) << i;
  EXPECT_LT(at(kChin).y(), at(kNoseTip).y() - 5.0f);
  // Left/right landmarks mirror each other about the midline (x → −x).
  const float midline_x = at(27).x();
  const auto& mirror = MirroredLandmarkIndex();
  for (int i = 0; i < kNumLandmarks; ++i) {
    const Eigen::Vector3f p = at(i), q = at(mirror[i]);
    EXPECT_NEAR(p.x() - midline_x, -(q.x() - midline_x), 0.05) << "landmark " << i + 1;
    EXPECT_NEAR(p.y(), q.y(), 0.05) << "landmark " << i + 1;
    EXPECT_NEAR(p.z(), q.z(), 0.05) << "landmark " << i + 1;
  }
}

TEST(IctImport, ShapesAreDeltasOfPlausibleSize) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const int jaw_open = model.ExpressionIndex("jawOpen");
  ASSERT_GE(jaw_open, 0);
  const int chin = model.landmark_vertex_ids[kChin];
  // jawOpen moves the chin down (−y) by centimetres; the NOTES give up to 4.2 cm over the mesh.
  EXPECT_LT(model.expression_basis(3 * chin + 1, jaw_open), -1.0f);
  EXPECT_NEAR(model.expression_basis.col(jaw_open).reshaped(3, model.num_vertices()).colwise().norm().maxCoeff(), 4.2,
              0.3);
  // An eye blink leaves the chin where it is (within the files' 6-digit rounding).
  EXPECT_LT(model.expression_basis.middleRows<3>(3 * chin).col(model.ExpressionIndex("eyeBlink_L")).norm(), 1e-3f);
  for (int i = 0; i < model.num_identities(); ++i) {
    const float largest = model.identity_basis.col(i).reshaped(3, model.num_vertices()).colwise().norm().maxCoeff();
    EXPECT_GT(largest, 0.01f) << "identity " << i;
    EXPECT_LT(largest, 3.0f) << "identity " << i;
  }
}

// A fake ICT directory whose vertex v sits at x = v (so renumbering is visible), with one triangle in
// the face, one across face and teeth, one in the head-and-neck part and one in the teeth.
TEST(IctImport, PartsOptionKeepsOnlyThoseVertices) {
  const auto dir = testing::ScratchDir("ict_import_parts");
  WriteText(dir / "vertex_indices.json", FakeVertexIndices());
  auto mesh = [](int moved_vertex) {
    std::string text;
    for (int v = 0; v < 26719; ++v) text += fmt::format("v {} 0 {}\n", v, v == moved_vertex ? 1 : 0);
    text += "vt 0 0\nvt 1 0\nvt 1 1\n";
    text += "f 1/1 2/2 3/3\nf 1/1 17040/2 17041/3\nf 9410/1 9411/2 9412/3\nf 17040/3 17041/2 17042/1 17043/1\n";
    return text;
  };
  WriteText(dir / "generic_neutral_mesh.obj", mesh(-1));
  WriteText(dir / "identity000.obj", mesh(0));
  WriteText(dir / "jawOpen.obj", mesh(17040));  // moves the second tooth vertex by +1 cm in z
  IctImportOptions options;
  options.parts = {"Teeth"};  // Face is always kept
  options.max_identities = 1;
  const FaceModel model = ImportIctModel(dir, options);
  ASSERT_EQ(model.parts.size(), 2u);
  EXPECT_EQ(model.parts[0].name, "Face");
  EXPECT_EQ(model.parts[0].first_vertex, 0);
  EXPECT_EQ(model.parts[1].name, "Teeth");
  EXPECT_EQ(model.parts[1].first_vertex, 9409);
  EXPECT_EQ(model.parts[1].vertex_count, 4412);
  ASSERT_EQ(model.num_vertices(), 9409 + 4412);
  // Face vertices keep their ids; ICT vertex 17039 (the first tooth vertex) becomes 9409.
  EXPECT_EQ(model.neutral_vertices(0, 9408), 9408.0f);
  EXPECT_EQ(model.neutral_vertices(0, 9409), 17039.0f);
  EXPECT_EQ(model.neutral_vertices(0, model.num_vertices() - 1), 21450.0f);
  // The head-and-neck triangle is dropped; the quad in the teeth becomes two triangles.
  Eigen::Matrix3Xi expected(3, 4);
  expected << 0, 0, 9409, 9409, 1, 9409, 9410, 9411, 2, 9410, 9411, 9412;
  EXPECT_EQ(model.triangles, expected);
  Eigen::Matrix3Xi expected_uvs(3, 4);
  expected_uvs << 0, 0, 2, 2, 1, 1, 1, 0, 2, 2, 0, 0;
  EXPECT_EQ(model.triangle_uvs, expected_uvs);
  // Deltas follow the renumbering: the moved tooth vertex is kept vertex 9410.
  EXPECT_EQ(model.expression_basis(3 * 9410 + 2, 0), 1.0f);
  EXPECT_EQ(model.expression_basis.cwiseAbs().sum(), 1.0f);
  EXPECT_EQ(model.identity_basis(2, 0), 1.0f);
  EXPECT_EQ(model.landmark_vertex_ids[67], 67);
}

TEST(IctImport, BadOptionsAreNamed) {
  IctImportOptions options;
  options.parts = {"Face", "Ears"};
  EXPECT_NE(testing::ErrorMessageOf([&] { options.Validate(); }).find("unknown part \"Ears\""), std::string::npos);
  options.parts = {"Teeth", "Teeth"};
  EXPECT_NE(testing::ErrorMessageOf([&] { options.Validate(); }).find("listed twice"), std::string::npos);
  options.parts = {};
  options.max_identities = 101;
  EXPECT_NE(testing::ErrorMessageOf([&] { options.Validate(); }).find("identities"), std::string::npos);
}

TEST(IctImport, MissingDirectoryAndFilesAreNamed) {
  const auto scratch = testing::ScratchDir("ict_import_missing");
  EXPECT_NE(testing::ErrorMessageOf([&] {
              ImportIctModel(scratch / "nowhere");
            }).find("nowhere: ICT-FaceKit directory does not exist"),
            std::string::npos);
  EXPECT_NE(testing::ErrorMessageOf([&] { ImportIctModel(scratch); }).find("vertex_indices.json: file does not exist"),
            std::string::npos);
  WriteText(scratch / "vertex_indices.json", "{\"expressions\": [\"jawOpen\"]");
  EXPECT_NE(testing::ErrorMessageOf([&] {
              ImportIctModel(scratch);
            }).find("vertex_indices.json: [json.exception.parse_error"),
            std::string::npos);
  WriteText(scratch / "vertex_indices.json",
            "{\"expressions\": [\"../../etc/passwd\"], \"idx_to_landmark_verts\": []}");
  EXPECT_NE(testing::ErrorMessageOf([&] {
              ImportIctModel(scratch);
            }).find("expression name \"../../etc/passwd\" is not a plain identifier"),
            std::string::npos);
  WriteText(scratch / "vertex_indices.json", FakeVertexIndices());
  EXPECT_NE(testing::ErrorMessageOf([&] { ImportIctModel(scratch); }).find("missing generic_neutral_mesh.obj"),
            std::string::npos);
}

TEST(IctImport, CorruptObjNamesFileAndLine) {
  const auto scratch = testing::ScratchDir("ict_import_corrupt");
  std::filesystem::create_directories(scratch / "FaceXModel");
  const auto dir = scratch / "FaceXModel";
  WriteText(dir / "vertex_indices.json", FakeVertexIndices());
  IctImportOptions options;
  options.max_identities = 1;
  options.parts = {};
  WriteText(dir / "generic_neutral_mesh.obj", "# neutral\nv 1 2 3\nv 1 abc 3\n");
  WriteText(dir / "identity000.obj", "v 1 2 3\n");
  WriteText(dir / "jawOpen.obj", "v 1 2 3\n");
  EXPECT_NE(testing::ErrorMessageOf([&] {
              ImportIctModel(scratch, options);
            }).find("generic_neutral_mesh.obj:3: cannot read the y coordinate from 'abc 3'"),
            std::string::npos);
  // A file cut in the middle of a line.
  WriteText(dir / "generic_neutral_mesh.obj", "v 1 2 3\nv 4 5");
  EXPECT_NE(testing::ErrorMessageOf([&] {
              ImportIctModel(scratch, options);
            }).find("generic_neutral_mesh.obj:2: line ends before the z coordinate"),
            std::string::npos);
  WriteText(dir / "generic_neutral_mesh.obj", "v 1 2 3\nv 4 5 6\nf 1 2 7\n");
  EXPECT_NE(testing::ErrorMessageOf([&] {
              ImportIctModel(scratch, options);
            }).find("generic_neutral_mesh.obj:3: vertex index 7 is outside the 2 defined so far"),
            std::string::npos);
  // A file cut at a line boundary: too few vertices for the ICT topology.
  WriteText(dir / "generic_neutral_mesh.obj", FakeObj(100));
  EXPECT_NE(testing::ErrorMessageOf([&] {
              ImportIctModel(scratch, options);
            }).find("generic_neutral_mesh.obj: 100 vertices, but the ICT-FaceKit light topology has 26719"),
            std::string::npos);
  // A valid neutral mesh and a broken shape file: the shape file and line are named.
  WriteText(dir / "generic_neutral_mesh.obj", FakeObj(26719));
  WriteText(dir / "identity000.obj", "v 1 2 3\nv 1 2 3\nv 1 2 3 \nv 1 2 x\n");
  EXPECT_NE(testing::ErrorMessageOf([&] {
              ImportIctModel(scratch, options);
            }).find("identity000.obj:4: cannot read the z coordinate"),
            std::string::npos);
  WriteText(dir / "identity000.obj", FakeObj(26000));
  EXPECT_NE(testing::ErrorMessageOf([&] {
              ImportIctModel(scratch, options);
            }).find("identity000.obj: 26000 vertices, but the neutral mesh has 26719"),
            std::string::npos);
  // With every file whole, the fake model imports (the landmarks are vertices 0..67 of the face).
  WriteText(dir / "identity000.obj", FakeObj(26719));
  WriteText(dir / "jawOpen.obj", FakeObj(26719));
  const FaceModel model = ImportIctModel(scratch, options);
  EXPECT_EQ(model.num_vertices(), 9409);
  EXPECT_EQ(model.num_triangles(), 1);
  EXPECT_EQ(model.identity_basis.norm(), 0.0f);
  EXPECT_EQ(model.expression_names, std::vector<std::string>{"jawOpen"});
}

TEST(IctImport, TruncatedXzIsNamed) {
  GOMBF_REQUIRE_SHARED(source, "data/ict-facekit/FaceXModel/jawOpen.obj.xz");
  const auto scratch = testing::ScratchDir("ict_import_xz");
  const std::vector<uint8_t> bytes = ReadFileBytes(source);
  const auto cut = scratch / "cut.obj.xz";
  WriteFileAtomically(cut, std::span(bytes).first(bytes.size() / 2));
  EXPECT_NE(testing::ErrorMessageOf([&] { detail::ReadMaybeXzFile(cut); }).find("cut.obj.xz: truncated xz data"),
            std::string::npos);
  // The whole file decompresses to the documented topology.
  const auto mesh = detail::ParseObj(detail::ReadMaybeXzFile(source), source.string(), false);
  EXPECT_EQ(mesh.num_vertices(), 26719);
  EXPECT_EQ(mesh.uvs.size(), 2u * 28911);
}

TEST(ObjReader, SplitsPolygonsAndReadsAllIndexForms) {
  const auto mesh = detail::ParseObj(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\r\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
      "f 1/1/1 2/2/1 3/3/1 4/4/1\nf -4/1 -2/3 -1/4\n",
      "mem.obj", false);
  EXPECT_EQ(mesh.num_vertices(), 4);
  EXPECT_EQ(mesh.triangle_vertices, (std::vector<int>{0, 1, 2, 0, 2, 3, 0, 2, 3}));
  EXPECT_EQ(mesh.triangle_uvs, (std::vector<int>{0, 1, 2, 0, 2, 3, 0, 2, 3}));
  EXPECT_NE(testing::ErrorMessageOf([] {
              detail::ParseObj("v 0 0 0\nf 1 1/1 1\n", "m.obj", false);
            }).find("m.obj:2: texture coordinate index 1 is outside the 0"),
            std::string::npos);
  EXPECT_NE(testing::ErrorMessageOf([] {
              detail::ParseObj("v 0 0 0\nv 0 0 0\nf 1 2\n", "m.obj", false);
            }).find("m.obj:3: a face needs at least 3"),
            std::string::npos);
}

}  // namespace
}  // namespace gombf
