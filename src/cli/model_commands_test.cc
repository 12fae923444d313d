// `gombf model info` and `gombf model import-ict` end to end on small inputs.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cli_run.h"
#include "gombf/model/model_file.h"
#include "test_support.h"
#include "testing/stand_in_face_models.h"

namespace gombf {
namespace {

TEST(ModelCommands, InfoPrintsTheModelsContents) {
  const auto dir = testing::ScratchDir("cli_model_info");
  const FaceModel model = testing::TinyFaceModel();
  WriteFaceModel(dir / "tiny.gfm", model);
  const auto info = testing::RunGombf("model info " + (dir / "tiny.gfm").string());
  ASSERT_EQ(info.status, 0) << info.output;
  for (const std::string& expected : std::vector<std::string>{
           "format GOMBFGFM version 2", "vertices:     4\n", "triangles:    2\n", "identities:   2\n",
           "expressions:  1\n", "   0 jawOpen\n", "Face               vertices [0, 4)", "contour lines: 17",
           "point  1:  2 candidates: 0 1", fmt::format("fingerprint:  {:016x}", model.Fingerprint())})
    EXPECT_NE(info.output.find(expected), std::string::npos) << "missing \"" << expected << "\" in\n" << info.output;
}

TEST(ModelCommands, ErrorsExitNonZeroNamingTheInput) {
  const auto dir = testing::ScratchDir("cli_model_errors");
  const auto missing = testing::RunGombf("model info " + (dir / "none.gfm").string());
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.output.find("none.gfm: face model file does not exist"), std::string::npos) << missing.output;
  const auto import =
      testing::RunGombf("model import-ict " + (dir / "no-ict").string() + " -o " + (dir / "x.gfm").string());
  EXPECT_EQ(import.status, 1);
  EXPECT_NE(import.output.find("no-ict: ICT-FaceKit directory does not exist"), std::string::npos) << import.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.gfm"));
  const auto parts = testing::RunGombf("model import-ict " + dir.string() + " -o " + (dir / "x.gfm").string() +
                                       " --parts 'Face,Ears'");
  EXPECT_EQ(parts.status, 1);
  EXPECT_NE(parts.output.find("unknown part \"Ears\""), std::string::npos) << parts.output;
}

}  // namespace
}  // namespace gombf
