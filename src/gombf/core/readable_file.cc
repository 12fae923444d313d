#include "gombf/core/readable_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "gombf/core/error.h"

namespace gombf {
namespace {

// "PATH: WHAT " or "PATH: ", what every reason is appended to.
std::string Subject(const std::filesystem::path& path, std::string_view what) {
  return what.empty() ? fmt::format("{}: ", path.string()) : fmt::format("{}: {} ", path.string(), what);
}

std::string KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISREG(mode)) return "a file";
  if (S_ISFIFO(mode)) return "a named pipe (FIFO)";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  return "not a file or directory";
}

// stat() that names the reason it failed; follows symbolic links.
struct stat StatOrFail(const std::filesystem::path& path, const std::string& subject) {
  struct stat status {};
  if (::stat(path.c_str(), &status) == 0) return status;
  const int error = errno;
  struct stat link {};
  if (error == ENOENT && ::lstat(path.c_str(), &link) == 0 && S_ISLNK(link.st_mode)) {
    std::error_code ignored;
    Fail("{}is a broken symbolic link (to {})", subject, std::filesystem::read_symlink(path, ignored).string());
  }
  if (error == ENOENT) Fail("{}does not exist", subject);
  if (error == ENOTDIR) Fail("{}does not exist (a part of the path is not a directory)", subject);
  if (error == EACCES) Fail("{}cannot be reached: permission denied on a folder of its path", subject);
  Fail("{}cannot be read ({})", subject, std::strerror(error));
}

}  // namespace

void CheckReadableFile(const std::filesystem::path& path, std::string_view what, bool allow_empty) {
  GOMBF_CHECK(!path.empty(), "{}no file given (empty path)", what.empty() ? "" : fmt::format("{}: ", what));
  const std::string subject = Subject(path, what);
  const struct stat status = StatOrFail(path, subject);
  if (S_ISDIR(status.st_mode)) Fail("{}is a directory, not a file", subject);
  GOMBF_CHECK(S_ISREG(status.st_mode), "{}is {}, not a regular file", subject, KindOf(status.st_mode));
  // open() rather than access(): it answers for this process's effective ids, ACLs and read-only mounts.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    if (errno == EACCES || errno == EPERM) Fail("{}cannot be read: permission denied", subject);
    Fail("{}cannot be opened for reading ({})", subject, std::strerror(errno));
  }
  ::close(fd);
  GOMBF_CHECK(allow_empty || status.st_size > 0, "{}is empty (0 bytes)", subject);
}

void CheckReadableFolder(const std::filesystem::path& path, std::string_view what) {
  GOMBF_CHECK(!path.empty(), "{}no folder given (empty path)", what.empty() ? "" : fmt::format("{}: ", what));
  const std::string subject = Subject(path, what);
  const struct stat status = StatOrFail(path, subject);
  GOMBF_CHECK(S_ISDIR(status.st_mode), "{}is {}, not a folder", subject, KindOf(status.st_mode));
  DIR* dir = ::opendir(path.c_str());
  if (!dir) {
    if (errno == EACCES || errno == EPERM) Fail("{}cannot be listed: permission denied", subject);
    Fail("{}cannot be listed ({})", subject, std::strerror(errno));
  }
  ::closedir(dir);
}

}  // namespace gombf
