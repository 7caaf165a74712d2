// spancal — client of spancald, the installer's tools, and the offline calibration tool
// (simulate sessions, solve them, compare with ground truth). docs/man/spancal.1.
#include <algorithm>
#include <cstring>
#include <iostream>
#include <map>

#include "calib/core/error.hpp"
#include "daemon/cli/commands.hpp"
#include "spancal_version.hpp"

namespace {

// Levenshtein distance, for "did you mean" on a mistyped command.
std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spancal: extrinsic calibration of cameras without a common field of view"};
  app.set_version_flag("--version", std::string("spancal ") + spancal::kVersion);
  app.option_defaults()->always_capture_default();  // --help shows every default
  app.require_subcommand(1);
  std::map<CLI::App*, spancal::cli::Runner> runners;
  auto add = [&](spancal::cli::Runner r) {
    runners[app.get_subcommands({}).back()] = std::move(r);
  };
  add(spancal::cli::addSimulateCommand(app));
  add(spancal::cli::addSolveCommand(app));
  add(spancal::cli::addCompareCommand(app));
  add(spancal::cli::addIntrinsicsCommand(app));
  add(spancal::cli::addReportCommand(app));
  add(spancal::cli::addFocusCommand(app));
  add(spancal::cli::addVerifyCommand(app));
  for (auto& [sub, run] : spancal::cli::addClientCommands(app)) runners[sub] = std::move(run);
  for (auto& [sub, run] : spancal::cli::addRigCommands(app)) runners[sub] = std::move(run);

  // A first word that is no command: name the closest ones instead of CLI11's "A subcommand
  // is required".
  if (argc > 1 && argv[1][0] != '-') {
    const std::string word = argv[1];
    std::vector<std::string> names;
    for (const CLI::App* s : app.get_subcommands({})) names.push_back(s->get_name());
    if (std::find(names.begin(), names.end(), word) == names.end()) {
      std::size_t best = std::string::npos;
      for (const auto& n : names) best = std::min(best, editDistance(word, n));
      std::string close;
      for (const auto& n : names)
        if ((editDistance(word, n) == best && best <= 2) ||
            (word.size() >= 2 && n.rfind(word, 0) == 0))
          close += (close.empty() ? "'" : " or '") + n + "'";
      std::cerr << "spancal: unknown command '" << word << "'"
                << (close.empty() ? "" : "; did you mean " + close + "?") << "\n"
                << "Run 'spancal --help' for the commands.\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    for (auto& [sub, run] : runners)
      if (sub->parsed()) return run();
  } catch (const spancal::InputError& e) {
    std::cerr << "spancal: error: " << e.what() << "\n";
    return 1;
  } catch (const spancal::SolveError& e) {
    std::cerr << "spancal: calibration failed: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "spancal: error: " << e.what() << "\n";
    return 1;
  }
  return 2;
}
