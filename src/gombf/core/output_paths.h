// The output policy of every gombf command, in one place:
//
//  * An output folder must be empty or absent, unless the command was given --overwrite: then the
//    files and subfolders gombf itself writes there (the command's OutputFolderLayout) are deleted
//    first, and anything else in the folder is left alone (and named in a log line). So a second run
//    never leaves an earlier run's frames, meshes or summary beside its own.
//  * An output (file or folder) must not be one of the command's inputs: equal paths, and paths that
//    resolve to the same file (symlinks, hard links: std::filesystem::equivalent), are refused, and so
//    is an --overwrite that would delete an input.
//  * A folder given where a file is written, or a file where a folder is written, is refused before
//    any work with one message naming the option and the path.
//
// Every check throws gombf::Error naming the option (e.g. "--out"), the path and the reason.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace gombf {

// What a command writes into its output folder: entry names relative to the folder, a trailing '/'
// marks a subfolder, '*' matches any run of characters within one name ("*.partial.*", "overlay_*.jpg").
struct OutputFolderLayout {
  std::vector<std::string> entries;
  // Also owned: children this says are gombf's by their content (e.g. the video folders of
  // `synth warp-video --faces`, whose names come from the input). Optional.
  std::function<bool(const std::filesystem::path& child)> owns_child;
  // True when `name` (a direct child's file name) is one of the entries (with or without the '/').
  bool OwnsName(std::string_view name) const;
  // OwnsName(its file name) or owns_child(child).
  bool Owns(const std::filesystem::path& child) const;
};

// True when the two paths name the same file or folder: std::filesystem::equivalent when both exist
// (symlinks and hard links included), else the same absolute, lexically normal path.
bool SameFile(const std::filesystem::path& a, const std::filesystem::path& b);

// Refuses `output` (the value of `option`) as a file to write when it is an existing folder, when its
// parent is an existing non-folder, or when it is the same file as any of `inputs` (empty inputs are
// ignored). Call before any work.
void CheckOutputFile(const std::filesystem::path& output, std::string_view option,
                     const std::vector<std::filesystem::path>& inputs = {});

// Makes `folder` (the value of `option`) ready for a fresh run: created when absent; refused when it
// is a file, the same folder as an input, or not empty and `overwrite` is false; with `overwrite`, the
// entries `layout` owns are deleted first (refused when an input lies among them). Call before any work.
void PrepareOutputFolder(const std::filesystem::path& folder, std::string_view option, bool overwrite,
                         const OutputFolderLayout& layout, const std::vector<std::filesystem::path>& inputs = {});

// True when `path` is `folder` or lies inside it (symlinks of existing parts resolved).
bool IsWithinFolder(const std::filesystem::path& path, const std::filesystem::path& folder);

// The same checks without touching anything (for commands that decide later whether to write).
void CheckOutputFolder(const std::filesystem::path& folder, std::string_view option, bool overwrite,
                       const OutputFolderLayout& layout, const std::vector<std::filesystem::path>& inputs = {});

// Deletes what `layout` owns in `folder` (nothing else); a missing folder is fine.
void ClearOwnedOutputs(const std::filesystem::path& folder, const OutputFolderLayout& layout);

// Where a command that was interrupted puts a result that is whole but incomplete (the labelled images
// so far, the synthetic images so far), so that nothing incomplete ever sits under the final name:
// "helen.gds" → "helen.interrupted.gds".
std::filesystem::path InterruptedOutputPath(const std::filesystem::path& path);

// The help text of every --overwrite flag.
inline constexpr char kOverwriteHelp[] =
    "Write into a non-empty output folder: first delete the files and subfolders gombf writes there "
    "(files of other programs are kept)";

}  // namespace gombf
