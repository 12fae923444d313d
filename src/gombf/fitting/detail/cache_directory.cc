#include "gombf/fitting/detail/cache_directory.h"

#include <cstdlib>

namespace gombf::detail {

std::filesystem::path GombfCacheDirectory() {
  if (const char* env = std::getenv("GOMBF_CACHE_DIR"); env && *env) return env;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return std::filesystem::path(xdg) / "gombf";
  if (const char* home = std::getenv("HOME"); home && *home) return std::filesystem::path(home) / ".cache/gombf";
  return {};
}

}  // namespace gombf::detail
