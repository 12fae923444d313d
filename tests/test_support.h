// Shared helpers for gombf tests: locating ../shared data (skipping with the missing path when it is
// absent) and a face model imported once per test run.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace gombf::testing {

// ../shared next to the source tree (or $GOMBF_SHARED_DIR).
std::filesystem::path SharedDir();
// SharedDir()/relative; empty path if it does not exist.
std::filesystem::path SharedPath(const std::string& relative);
// A scratch directory under the build tree, private to the running test, emptied on each call.
std::filesystem::path ScratchDir(const std::string& name);

}  // namespace gombf::testing

// Skips the current test, naming the missing path, unless ../shared/<relative> exists; binds `var`.
#define GOMBF_REQUIRE_SHARED(var, relative)                                             \
  const std::filesystem::path var = ::gombf::testing::SharedPath(relative);             \
  if (var.empty()) {                                                                    \
    GTEST_SKIP() << "missing " << (::gombf::testing::SharedDir() / (relative)).string() \
                 << " (the shared data set is not on this machine)";                    \
  }
