#include "gombf/core/output_paths.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <system_error>

#include "gombf/core/error.h"

namespace gombf {

namespace fs = std::filesystem;

namespace {

// '*' matches any run of characters (no other wildcards: names are gombf's own).
bool GlobMatch(std::string_view pattern, std::string_view name) {
  if (pattern.empty()) return name.empty();
  if (pattern.front() == '*') {
    for (size_t skip = 0; skip <= name.size(); ++skip)
      if (GlobMatch(pattern.substr(1), name.substr(skip))) return true;
    return false;
  }
  return !name.empty() && pattern.front() == name.front() && GlobMatch(pattern.substr(1), name.substr(1));
}

// Absolute, symlinks of the existing part resolved, lexically normal: comparable even when the path
// does not exist yet.
fs::path Resolved(const fs::path& path) {
  std::error_code error;
  fs::path resolved = fs::weakly_canonical(fs::absolute(path), error);
  if (error) resolved = fs::absolute(path).lexically_normal();
  return resolved;
}

bool IsWithin(const fs::path& inner, const fs::path& outer) {
  const fs::path a = Resolved(inner), b = Resolved(outer);
  auto [b_end, a_it] = std::mismatch(b.begin(), b.end(), a.begin(), a.end());
  // A trailing empty element ("dir/") is not a difference.
  while (b_end != b.end() && b_end->empty()) ++b_end;
  return b_end == b.end();
}

std::string EntryName(const fs::directory_entry& entry) {
  std::error_code error;
  return entry.path().filename().string() + (entry.is_directory(error) && !entry.is_symlink(error) ? "/" : "");
}

std::vector<fs::directory_entry> Entries(const fs::path& folder) {
  std::vector<fs::directory_entry> entries;
  std::error_code error;
  for (fs::directory_iterator it(folder, error), end; !error && it != end; it.increment(error)) entries.push_back(*it);
  GOMBF_CHECK(!error, "{}: cannot list the folder ({})", folder.string(), error.message());
  std::sort(entries.begin(), entries.end(),
            [](const auto& a, const auto& b) { return a.path().filename() < b.path().filename(); });
  return entries;
}

std::string ListSome(const std::vector<std::string>& names) {
  constexpr size_t kShown = 4;
  std::string text;
  for (size_t i = 0; i < std::min(names.size(), kShown); ++i) text += (i ? ", " : "") + names[i];
  if (names.size() > kShown) text += fmt::format(", … {} entries in all", names.size());
  return text;
}

void CheckNotAnInput(const fs::path& output, std::string_view option, const std::vector<fs::path>& inputs,
                     std::string_view kind) {
  for (const fs::path& input : inputs) {
    if (input.empty()) continue;
    GOMBF_CHECK(!SameFile(output, input), "{} {}: is the same {} as the input {}; writing it would destroy the input",
                option, output.string(), kind, input.string());
  }
}

}  // namespace

bool OutputFolderLayout::OwnsName(std::string_view name) const {
  if (!name.empty() && name.back() == '/') name.remove_suffix(1);
  for (std::string_view entry : entries) {
    if (!entry.empty() && entry.back() == '/') entry.remove_suffix(1);
    if (GlobMatch(entry, name)) return true;
  }
  return false;
}

bool IsWithinFolder(const fs::path& path, const fs::path& folder) { return IsWithin(path, folder); }

bool OutputFolderLayout::Owns(const fs::path& child) const {
  return OwnsName(child.filename().string()) || (owns_child && owns_child(child));
}

bool SameFile(const fs::path& a, const fs::path& b) {
  std::error_code error;
  if (fs::exists(a, error) && fs::exists(b, error)) {
    const bool same = fs::equivalent(a, b, error);
    if (!error) return same;
  }
  return Resolved(a) == Resolved(b);
}

void CheckOutputFile(const fs::path& output, std::string_view option, const std::vector<fs::path>& inputs) {
  GOMBF_CHECK(!output.empty(), "{}: the output file name is empty", option);
  std::error_code error;
  GOMBF_CHECK(!fs::is_directory(output, error), "{} {}: is a folder, but a file is written here; give a file name",
              option, output.string());
  const fs::path parent = fs::absolute(output).parent_path();
  GOMBF_CHECK(!fs::exists(parent, error) || fs::is_directory(parent, error),
              "{} {}: {} is not a folder, so the file cannot be written there", option, output.string(),
              parent.string());
  CheckNotAnInput(output, option, inputs, "file");
}

void CheckOutputFolder(const fs::path& folder, std::string_view option, bool overwrite,
                       const OutputFolderLayout& layout, const std::vector<fs::path>& inputs) {
  GOMBF_CHECK(!folder.empty(), "{}: the output folder name is empty", option);
  std::error_code error;
  GOMBF_CHECK(!fs::exists(folder, error) || fs::is_directory(folder, error),
              "{} {}: is a file, but a folder is written here; give a folder name", option, folder.string());
  CheckNotAnInput(folder, option, inputs, "folder");
  if (!fs::is_directory(folder, error)) return;
  std::vector<std::string> names;
  for (const fs::directory_entry& entry : Entries(folder)) names.push_back(EntryName(entry));
  if (names.empty()) return;
  GOMBF_CHECK(overwrite,
              "{} {}: the folder is not empty ({}); give --overwrite to replace what gombf wrote there, or choose "
              "an empty or new folder",
              option, folder.string(), ListSome(names));
  for (const fs::directory_entry& entry : Entries(folder)) {
    if (!layout.Owns(entry.path())) continue;
    for (const fs::path& input : inputs)
      GOMBF_CHECK(input.empty() || !IsWithin(input, entry.path()),
                  "{} {}: --overwrite would delete {}, which holds the input {}; choose another output folder", option,
                  folder.string(), entry.path().string(), input.string());
  }
}

void ClearOwnedOutputs(const fs::path& folder, const OutputFolderLayout& layout) {
  std::error_code error;
  if (!fs::is_directory(folder, error)) return;
  std::vector<std::string> kept;
  for (const fs::directory_entry& entry : Entries(folder)) {
    if (!layout.Owns(entry.path())) {
      kept.push_back(EntryName(entry));
      continue;
    }
    fs::remove_all(entry.path(), error);
    GOMBF_CHECK(!error, "{}: cannot delete the earlier output ({})", entry.path().string(), error.message());
  }
  if (!kept.empty())
    spdlog::info("{}: kept {} entr{} gombf does not write: {}", folder.string(), kept.size(),
                 kept.size() == 1 ? "y" : "ies", ListSome(kept));
}

fs::path InterruptedOutputPath(const fs::path& path) {
  fs::path result = path;
  result.replace_filename(path.stem().string() + ".interrupted" + path.extension().string());
  return result;
}

void PrepareOutputFolder(const fs::path& folder, std::string_view option, bool overwrite,
                         const OutputFolderLayout& layout, const std::vector<fs::path>& inputs) {
  CheckOutputFolder(folder, option, overwrite, layout, inputs);
  if (overwrite) ClearOwnedOutputs(folder, layout);
  std::error_code error;
  fs::create_directories(folder, error);
  GOMBF_CHECK(!error, "{} {}: cannot create the folder ({})", option, folder.string(), error.message());
}

}  // namespace gombf
