// One check for every file gombf reads, before any reader (gombf's own, OpenCV's, matio's) opens it,
// so a bad path fails with its real reason instead of whatever the reader makes of it: OpenCV called an
// unreadable file "not a format OpenCV reads", a directory read as a file ended in std::bad_alloc (its
// size reads as -1), and opening a named pipe without a writer blocks forever.
#pragma once

#include <filesystem>
#include <string_view>

namespace gombf {

// Fails with a gombf::Error "PATH: WHAT REASON" (e.g. "x.gmbf: tracker file is a directory, not a file";
// "PATH: REASON" when `what` is empty) unless `path` is an existing regular file (symbolic links
// followed) that this process may open for reading. Reasons: does not exist, is a broken symbolic link,
// is a directory, is a named pipe / socket / device (not a regular file), has no read permission (or
// another open() error by its errno text) and, unless `allow_empty`, is empty. Never blocks: a FIFO is
// refused by its type before anything opens it.
void CheckReadableFile(const std::filesystem::path& path, std::string_view what = "", bool allow_empty = false);

// The same for a folder gombf lists: exists, is a directory (not a file), may be listed.
void CheckReadableFolder(const std::filesystem::path& path, std::string_view what = "");

}  // namespace gombf
