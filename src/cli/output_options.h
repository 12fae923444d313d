// The command-line side of the output policy (gombf/core/output_paths.h): the --overwrite flag, and
// input lists built from option values (comma lists split, empty values dropped).
#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "cli/list_options.h"
#include "gombf/core/output_paths.h"

namespace gombf::cli {

inline CLI::Option* AddOverwriteFlag(CLI::App* command, bool& overwrite) {
  return command->add_flag("--overwrite", overwrite, kOverwriteHelp);
}

// Every path named by `values` (each may be a comma list), for the "output is not an input" checks.
inline std::vector<std::filesystem::path> InputPaths(std::initializer_list<std::vector<std::string>> values) {
  std::vector<std::filesystem::path> paths;
  for (const auto& list : values)
    for (const auto& value : list)
      for (const auto& path : SplitCommaList(value))
        if (!path.empty()) paths.emplace_back(path);
  return paths;
}

}  // namespace gombf::cli
