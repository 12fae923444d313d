// The top-level help and version: every command under one heading of the group table.
#include <gtest/gtest.h>

#include "cli/command_registry.h"
#include "cli_run.h"
#include "gombf/core/version.h"

namespace gombf {
namespace {

TEST(CliHelp, ListsEveryCommandUnderItsGroupHeading) {
  const testing::CliResult run = testing::RunGombf("--help");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_EQ(run.output.find(cli::kUngroupedCommands), std::string::npos) << run.output;
  // Each heading once, in this order, with its commands after it.
  size_t at = 0;
  for (const auto& [heading, command] :
       std::vector<std::pair<std::string, std::string>>{{"Face model and training data:", "label"},
                                                        {"Training:", "train-dlib"},
                                                        {"Tracking:", "track"},
                                                        {"Evaluation and benchmarks:", "track-vs-dlib"},
                                                        {"Demo:", "demo"}}) {
    const size_t heading_at = run.output.find(heading, at);
    ASSERT_NE(heading_at, std::string::npos) << heading << "\n" << run.output;
    EXPECT_EQ(run.output.find(heading, heading_at + 1), std::string::npos) << heading;
    EXPECT_NE(run.output.find("\n  " + command + " ", heading_at), std::string::npos) << command;
    at = heading_at;
  }
  EXPECT_EQ(run.output.find("Subcommands:"), std::string::npos) << run.output;
}

TEST(CliHelp, VersionIsTheProjectsVersion) {
  const testing::CliResult run = testing::RunGombf("--version");
  EXPECT_EQ(run.status, 0);
  EXPECT_EQ(run.output, std::string(kVersion) + "\n");
}

}  // namespace
}  // namespace gombf
