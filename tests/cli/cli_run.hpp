#pragma once
// Runs the `spancal` binary under test (SPANCAL_CLI, set by tests/cli/CMakeLists.txt) and
// captures its exit code and output: shared by the CLI test files.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace spancal::testing {

struct CliRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

inline CliRun runCli(const std::string& args) {
  const std::string cmd = std::string(SPANCAL_CLI) + " " + args + " 2>&1";
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace spancal::testing
