// spancal — offline calibration tool: simulate sessions, solve them, compare with ground truth.
#include <iostream>
#include <map>

#include "calib/core/error.hpp"
#include "daemon/cli/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"spancal: extrinsic calibration of cameras without a common field of view"};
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
    std::cerr << "spancal: internal error: " << e.what() << "\n";
    return 1;
  }
  return 2;
}
