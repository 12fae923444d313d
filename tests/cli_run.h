// Runs the gombf binary (GOMBF_CLI, defined for gombf_cli_test) with arguments and captures its exit
// status and combined stdout/stderr, for end-to-end command tests.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace gombf::testing {

struct CliResult {
  int status = -1;
  std::string output;
};

// `environment` (e.g. "GOMBF_SIMD=avx2") is put before the command.
inline CliResult RunGombf(const std::string& arguments, const std::string& environment = "") {
  const std::string command = environment + " " + std::string(GOMBF_CLI) + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return {};
  CliResult result;
  char buffer[4096];
  while (size_t n = fread(buffer, 1, sizeof buffer, pipe)) result.output.append(buffer, n);
  const int status = pclose(pipe);
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace gombf::testing
