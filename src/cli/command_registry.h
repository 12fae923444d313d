// Subcommands register themselves: each src/cli/*.cc defines a static CommandRegistration that adds
// its subcommand(s) to the CLI11 app, so commands live beside their own code and main.cc stays small.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace gombf::cli {

using CommandSetup = std::function<void(CLI::App& app)>;

struct CommandRegistration {
  // `order` sorts the help listing.
  CommandRegistration(int order, CommandSetup setup);
};

// Registers every command and files each under its help heading (the table in main.cc).
void SetUpAllCommands(CLI::App& app);
inline constexpr char kUngroupedCommands[] = "Commands missing from the help's group table";

// Finds or creates a group subcommand such as "model" or "synth" shared by several files.
CLI::App* GroupCommand(CLI::App& app, const std::string& name, const std::string& description);

}  // namespace gombf::cli
