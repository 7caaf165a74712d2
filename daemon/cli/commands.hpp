#pragma once
// Sub-commands of the spancal tool. Each registers its options on the CLI11 app and returns
// the exit code when run (0 success, 1 failure with a message on stderr, 2 usage).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <utility>
#include <vector>

namespace spancal::cli {

using Runner = std::function<int()>;

Runner addSimulateCommand(CLI::App& app);
Runner addSolveCommand(CLI::App& app);
Runner addCompareCommand(CLI::App& app);
Runner addIntrinsicsCommand(CLI::App& app);
Runner addReportCommand(CLI::App& app);
Runner addFocusCommand(CLI::App& app);
Runner addVerifyCommand(CLI::App& app);
// The daemon client: status, start, confirm, abort, retry, commit, history, export, watch.
std::vector<std::pair<CLI::App*, Runner>> addClientCommands(CLI::App& app);
// `watch --commits`: prints the current revision, then one line per revision committed into the
// extrinsics folder `dir`, until `count` lines (0: for ever).
int watchCommits(const std::filesystem::path& dir, int count, bool as_json);
// The installer's tools: cameras, gpio list|watch|pulse, config init.
std::vector<std::pair<CLI::App*, Runner>> addRigCommands(CLI::App& app);

}  // namespace spancal::cli
