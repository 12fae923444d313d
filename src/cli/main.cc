// gombf: the command-line front end. Errors from any layer end here as one message and exit code 1.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <exception>

#include "cli/command_registry.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/core/version.h"

namespace gombf::cli {

namespace {
std::vector<std::pair<int, CommandSetup>>& Registry() {
  static std::vector<std::pair<int, CommandSetup>> registry;
  return registry;
}
}  // namespace

CommandRegistration::CommandRegistration(int order, CommandSetup setup) {
  Registry().emplace_back(order, std::move(setup));
}

namespace {
// The help lists the commands under these headings, in the registration order within each.
struct CommandGroup {
  const char* heading;
  std::vector<std::string> commands;
};
const std::vector<CommandGroup>& CommandGroups() {
  static const std::vector<CommandGroup> groups = {
      {"Face model and training data", {"model", "label", "fit", "synth"}},
      {"Training", {"train", "train-dlib", "train-plot", "tracker-info", "tracker-convert"}},
      {"Tracking", {"track"}},
      {"Evaluation and benchmarks", {"track-eval", "track-vs-dlib", "eval", "eval-dlib", "bench", "experiment"}},
      {"Demo", {"demo"}},
  };
  return groups;
}
}  // namespace

void SetUpAllCommands(CLI::App& app) {
  auto& registry = Registry();
  std::stable_sort(registry.begin(), registry.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [order, setup] : registry) setup(app);
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    sub->group(kUngroupedCommands);  // a command missing from the table shows under this (a test fails on it)
    for (const CommandGroup& group : CommandGroups())
      if (std::find(group.commands.begin(), group.commands.end(), sub->get_name()) != group.commands.end())
        sub->group(group.heading);
  }
}

CLI::App* GroupCommand(CLI::App& app, const std::string& name, const std::string& description) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    if (sub->get_name() == name) return sub;
  CLI::App* group = app.add_subcommand(name, description);
  group->require_subcommand(1);
  return group;
}

}  // namespace gombf::cli

int main(int argc, char** argv) {
  CLI::App app{"gombf: real-time 3D facial tracking with a cascade of globally-optimised modular boosted ferns"};
  app.set_version_flag("--version", gombf::kVersion);
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "Debug logging");
  app.parse_complete_callback([&verbose] {
    if (verbose) spdlog::set_level(spdlog::level::debug);
  });
  gombf::cli::SetUpAllCommands(app);
  gombf::InstallInterruptHandler();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const gombf::Error& e) {
    std::fprintf(stderr, "gombf: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gombf: error: %s\n", e.what());
    return 1;
  }
  if (gombf::InterruptRequested()) {
    std::fprintf(stderr, "gombf: interrupted; what was finished is kept\n");
    return 130;
  }
  return 0;
}
