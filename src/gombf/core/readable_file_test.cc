#include "gombf/core/readable_file.h"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "gombf/core/binary_file.h"
#include "error_message.h"
#include "test_support.h"

namespace gombf {
namespace {

// Issue 13 class 6: every kind of path that is not a readable file gets its own reason.
TEST(ReadableFile, EveryWrongKindOfPathSaysWhy) {
  const auto dir = testing::ScratchDir("readable_file_kinds");
  std::filesystem::create_directories(dir / "folder");
  { std::ofstream(dir / "empty"); }
  { std::ofstream(dir / "full") << "x"; }
  ASSERT_EQ(mkfifo((dir / "pipe").c_str(), 0600), 0);
  std::filesystem::create_symlink(dir / "gone", dir / "dangling");
  std::filesystem::create_symlink(dir / "full", dir / "link");
  const auto check = [](const std::filesystem::path& path, bool allow_empty = false) {
    return testing::ErrorMessageOf([&] { CheckReadableFile(path, "tracker file", allow_empty); });
  };
  const std::string d = dir.string();
  EXPECT_EQ(check(dir / "full"), "(no error)");
  EXPECT_EQ(check(dir / "link"), "(no error)");
  EXPECT_EQ(check(dir / "empty", true), "(no error)");
  EXPECT_EQ(check(dir / "folder"), d + "/folder: tracker file is a directory, not a file");
  EXPECT_EQ(check(dir / "empty"), d + "/empty: tracker file is empty (0 bytes)");
  // Refused by its type before anything opens it: opening a FIFO without a writer would block forever.
  EXPECT_EQ(check(dir / "pipe"), d + "/pipe: tracker file is a named pipe (FIFO), not a regular file");
  EXPECT_EQ(check("/dev/null"), "/dev/null: tracker file is a character device, not a regular file");
  EXPECT_EQ(check(dir / "absent"), d + "/absent: tracker file does not exist");
  EXPECT_EQ(check(dir / "full" / "below"),
            d + "/full/below: tracker file does not exist (a part of the path is not a directory)");
  EXPECT_EQ(check(dir / "dangling"), d + "/dangling: tracker file is a broken symbolic link (to " + d + "/gone)");
  EXPECT_EQ(check(""), "tracker file: no file given (empty path)");
  EXPECT_EQ(testing::ErrorMessageOf([&] { CheckReadableFile(dir / "folder"); }),
            d + "/folder: is a directory, not a file");

  EXPECT_EQ(testing::ErrorMessageOf([&] { CheckReadableFolder(dir / "folder", "image folder"); }), "(no error)");
  EXPECT_EQ(testing::ErrorMessageOf([&] { CheckReadableFolder(dir / "full", "image folder"); }),
            d + "/full: image folder is a file, not a folder");
  EXPECT_EQ(testing::ErrorMessageOf([&] { CheckReadableFolder(dir / "nowhere", "image folder"); }),
            d + "/nowhere: image folder does not exist");
}

// ReadFileBytes and MappedFile, under every reader, go through the check: a directory no longer reads as
// a file of size -1 (std::bad_alloc), a FIFO no longer blocks.
TEST(ReadableFile, ReadFileBytesAndMappedFileRefuseDirectoriesAndPipes) {
  const auto dir = testing::ScratchDir("readable_file_readers");
  std::filesystem::create_directories(dir / "folder");
  ASSERT_EQ(mkfifo((dir / "pipe").c_str(), 0600), 0);
  const std::string d = dir.string();
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadFileBytes(dir / "folder"); }), d + "/folder: is a directory, not a file");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadFileBytes(dir / "pipe"); }),
            d + "/pipe: is a named pipe (FIFO), not a regular file");
  EXPECT_EQ(testing::ErrorMessageOf([&] { MappedFile file(dir / "folder"); }),
            d + "/folder: is a directory, not a file");
  EXPECT_EQ(testing::ErrorMessageOf([&] { MappedFile file("/dev/zero"); }),
            "/dev/zero: is a character device, not a regular file");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadContainer(dir / "folder", "GOMBFTRK", 1, 1); }),
            d + "/folder: is a directory, not a file");
}

// A file without read permission: as root every file is readable, so the check runs in a child that
// drops to the unprivileged user "nobody" (skipped when the tests do not run as root, where the file's
// own mode is enough).
TEST(ReadableFile, NoReadPermissionIsNamed) {
  // In the system's temporary folder: the build folder's parents may be closed to other users.
  const auto dir = std::filesystem::temp_directory_path() / ("gombf-readable-file-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::filesystem::permissions(dir, std::filesystem::perms::all);  // "nobody" may enter
  const auto locked = dir / "locked.gmbf";
  { std::ofstream(locked) << "GOMBFTRK"; }
  std::filesystem::permissions(locked, std::filesystem::perms::owner_write);
  const std::string expected = locked.string() + ": tracker file cannot be read: permission denied";
  if (geteuid() != 0) {
    EXPECT_EQ(testing::ErrorMessageOf([&] { CheckReadableFile(locked, "tracker file"); }), expected);
    return;
  }
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (setgid(65534) != 0 || setuid(65534) != 0) _exit(2);
    _exit(testing::ErrorMessageOf([&] { CheckReadableFile(locked, "tracker file"); }) == expected ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  if (WEXITSTATUS(status) == 2) GTEST_SKIP() << "cannot drop to uid 65534";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "as uid 65534 the message was not: " << expected;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace gombf
