#include "test_support.h"

#include <cstdlib>

namespace gombf::testing {

std::filesystem::path SharedDir() {
  if (const char* env = std::getenv("GOMBF_SHARED_DIR")) return env;
  return std::filesystem::path(GOMBF_SOURCE_DIR).parent_path() / "shared";
}

std::filesystem::path SharedPath(const std::string& relative) {
  const auto path = SharedDir() / relative;
  return std::filesystem::exists(path) ? path : std::filesystem::path();
}

std::filesystem::path ScratchDir(const std::string& name) {
  const auto dir = std::filesystem::path(GOMBF_BINARY_DIR) / "test-scratch" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace gombf::testing
