// The output policy (output_paths.h): folders for files, outputs equal to inputs (paths, symlinks, hard
// links), non-empty output folders, --overwrite clearing only gombf's own entries.
#include "gombf/core/output_paths.h"

#include <gtest/gtest.h>

#include <fstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "error_message.h"
#include "test_support.h"

namespace gombf {
namespace {

namespace fs = std::filesystem;

void Touch(const fs::path& path, const std::string& text = "x") {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

bool AnyPartialFile(const fs::path& folder) {
  for (const auto& entry : fs::recursive_directory_iterator(folder))
    if (entry.path().filename().string().find(".partial") != std::string::npos) return true;
  return false;
}

TEST(OutputPaths, AFolderWhereAFileIsWrittenIsOneClearMessage) {
  const fs::path dir = testing::ScratchDir("output_paths_folder");
  fs::create_directories(dir / "taken.gds");
  EXPECT_EQ(testing::ErrorMessageOf([&] { CheckOutputFile(dir / "taken.gds", "--out"); }),
            "--out " + (dir / "taken.gds").string() + ": is a folder, but a file is written here; give a file name");
  // The writer itself refuses too, before creating its temporary file.
  const std::string message = testing::ErrorMessageOf([&] { WriteTextFileAtomically(dir / "taken.gds", "text"); });
  EXPECT_NE(message.find("taken.gds: is a folder"), std::string::npos) << message;
  EXPECT_FALSE(AnyPartialFile(dir));
  // A parent that is a file.
  Touch(dir / "plain");
  EXPECT_NE(
      testing::ErrorMessageOf([&] { CheckOutputFile(dir / "plain" / "x.json", "--json"); }).find("is not a folder"),
      std::string::npos);
  const std::string below = testing::ErrorMessageOf([&] { WriteTextFileAtomically(dir / "plain" / "x.json", "text"); });
  EXPECT_NE(below.find("x.json: cannot create its folder"), std::string::npos) << below;
  EXPECT_NO_THROW(CheckOutputFile(dir / "new" / "x.json", "--json"));
}

TEST(OutputPaths, AnOutputThatIsAnInputIsRefusedThroughLinksToo) {
  const fs::path dir = testing::ScratchDir("output_paths_same");
  Touch(dir / "model.gfm");
  EXPECT_NE(testing::ErrorMessageOf([&] {
              CheckOutputFile(dir / "model.gfm", "--out", {dir / "model.gfm"});
            }).find("is the same file as the input"),
            std::string::npos);
  // The same file by another spelling, a symlink and a hard link.
  EXPECT_NE(testing::ErrorMessageOf([&] { CheckOutputFile(dir / "." / "model.gfm", "--out", {dir / "model.gfm"}); }),
            "(no error)");
  fs::create_symlink(dir / "model.gfm", dir / "link.gfm");
  EXPECT_NE(testing::ErrorMessageOf([&] { CheckOutputFile(dir / "link.gfm", "--out", {dir / "model.gfm"}); }),
            "(no error)");
  fs::create_hard_link(dir / "model.gfm", dir / "hard.gfm");
  EXPECT_NE(testing::ErrorMessageOf([&] { CheckOutputFile(dir / "hard.gfm", "--out", {dir / "model.gfm"}); }),
            "(no error)");
  EXPECT_NO_THROW(CheckOutputFile(dir / "other.gfm", "--out", {dir / "model.gfm", ""}));
  EXPECT_TRUE(SameFile(dir / "sub" / ".." / "x", dir / "x"));  // neither exists: compared as paths
}

TEST(OutputPaths, ANonEmptyFolderNeedsOverwriteWhichClearsOnlyGombfsEntries) {
  const fs::path dir = testing::ScratchDir("output_paths_folder_policy");
  const OutputFolderLayout layout{{"tracking.csv", "landmarks/", "*.partial.*"}};
  const fs::path out = dir / "run";
  EXPECT_NO_THROW(PrepareOutputFolder(out, "--out", false, layout));  // absent: created
  EXPECT_TRUE(fs::is_directory(out));
  EXPECT_NO_THROW(PrepareOutputFolder(out, "--out", false, layout));  // empty: fine
  Touch(out / "tracking.csv");
  Touch(out / "landmarks" / "000007.pts");
  Touch(out / "overlay.mp4.partial.123");
  Touch(out / "notes.txt");
  const std::string refused = testing::ErrorMessageOf([&] { PrepareOutputFolder(out, "--out", false, layout); });
  EXPECT_NE(refused.find("the folder is not empty (landmarks/, notes.txt, overlay.mp4.partial.123, tracking.csv)"),
            std::string::npos)
      << refused;
  EXPECT_NE(refused.find("give --overwrite"), std::string::npos) << refused;
  EXPECT_TRUE(fs::exists(out / "tracking.csv"));  // nothing touched
  PrepareOutputFolder(out, "--out", true, layout);
  EXPECT_FALSE(fs::exists(out / "tracking.csv"));
  EXPECT_FALSE(fs::exists(out / "landmarks"));
  EXPECT_FALSE(fs::exists(out / "overlay.mp4.partial.123"));
  EXPECT_TRUE(fs::exists(out / "notes.txt"));  // not gombf's: kept
}

TEST(OutputPaths, OverwriteNeverDeletesAnInputAndAFileIsNoFolder) {
  const fs::path dir = testing::ScratchDir("output_paths_inputs");
  const OutputFolderLayout layout{{"landmarks/", "summary.json"}};
  Touch(dir / "run" / "landmarks" / "000001.pts");
  const fs::path input = dir / "run" / "landmarks";
  const std::string message =
      testing::ErrorMessageOf([&] { PrepareOutputFolder(dir / "run", "--out", true, layout, {input}); });
  EXPECT_NE(message.find("--overwrite would delete"), std::string::npos) << message;
  EXPECT_TRUE(fs::exists(dir / "run" / "landmarks" / "000001.pts"));
  EXPECT_NE(testing::ErrorMessageOf([&] {
              PrepareOutputFolder(dir / "run", "--out", true, layout, {dir / "run"});
            }).find("is the same folder as the input"),
            std::string::npos);
  Touch(dir / "file");
  EXPECT_NE(testing::ErrorMessageOf([&] {
              PrepareOutputFolder(dir / "file", "--out", false, layout);
            }).find("is a file, but a folder is written here"),
            std::string::npos);
  // owns_child: entries recognised by their content.
  OutputFolderLayout by_content;
  by_content.owns_child = [](const fs::path& child) { return fs::exists(child / "source.txt"); };
  Touch(dir / "videos" / "a_face" / "source.txt");
  Touch(dir / "videos" / "mine" / "other.txt");
  ClearOwnedOutputs(dir / "videos", by_content);
  EXPECT_FALSE(fs::exists(dir / "videos" / "a_face"));
  EXPECT_TRUE(fs::exists(dir / "videos" / "mine"));
}

TEST(OutputPaths, InterruptedOutputsHaveTheirOwnName) {
  EXPECT_EQ(InterruptedOutputPath("out/helen.gds"), fs::path("out/helen.interrupted.gds"));
  EXPECT_EQ(InterruptedOutputPath("train.gds"), fs::path("train.interrupted.gds"));
  EXPECT_TRUE(IsWithinFolder("a/b/c", "a/b"));
  EXPECT_TRUE(IsWithinFolder("a/b", "a/b/"));
  EXPECT_FALSE(IsWithinFolder("a/bc", "a/b"));
}

}  // namespace
}  // namespace gombf
