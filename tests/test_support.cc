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
  // Under the running test's own folder: ctest runs tests as parallel processes, and two tests that
  // asked for the same name would otherwise empty each other's files.
  std::filesystem::path dir = std::filesystem::path(GOMBF_BINARY_DIR) / "test-scratch";
  // ctest also re-runs whole test binaries with GOMBF_SIMD capped, alongside the same tests run one by
  // one: each level gets its own folders.
  if (const char* simd = std::getenv("GOMBF_SIMD"); simd && *simd) dir /= std::string("simd-") + simd;
  if (const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info())
    dir /= std::string(test->test_suite_name()) + "." + test->name();
  dir /= name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace gombf::testing
