// spancal — client of spancald, the installer's tools, and the offline calibration tool
// (simulate sessions, solve them, compare with ground truth). docs/man/spancal.1.
#include <algorithm>
#include <cstring>
#include <iostream>
#include <map>
#include <string>
#include <vector>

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

// The names in `names` closest to `word` (edit distance ≤ 2, or `word` a prefix), quoted.
std::string closest(const std::string& word, const std::vector<std::string>& names) {
  std::size_t best = std::string::npos;
  for (const auto& n : names) best = std::min(best, editDistance(word, n));
  std::string close;
  for (const auto& n : names)
    if ((editDistance(word, n) == best && best <= 2) || (word.size() >= 2 && n.rfind(word, 0) == 0))
      close += (close.empty() ? "'" : " or '") + n + "'";
  return close;
}

// Walks the command words (`spancal gpio list`) and then the long options of the command they
// name. Returns 2 after saying what is wrong and what was probably meant, or 0.
int refuseUnknownWords(CLI::App& app, int argc, char** argv) {
  CLI::App* at = &app;
  std::string path = "spancal";
  int i = 1;
  for (; i < argc && argv[i][0] != '-'; ++i) {
    const std::string word = argv[i];
    const auto subs = at->get_subcommands({});
    if (subs.empty()) break;
    const auto it = std::find_if(subs.begin(), subs.end(),
                                 [&](const CLI::App* s) { return s->get_name() == word; });
    if (it != subs.end()) {
      at = *it;
      path += " " + word;
      continue;
    }
    // A command that takes positional arguments besides its subcommands: the word is one.
    if (!at->get_options([](const CLI::Option* o) { return o->get_positional(); }).empty()) break;
    std::vector<std::string> names;
    for (const CLI::App* s : subs) names.push_back(s->get_name());
    const std::string close = closest(word, names);
    std::cerr << path << ": unknown command '" << word << "'"
              << (close.empty() ? "" : "; did you mean " + close + "?") << "\n"
              << "Run '" << path << " --help' for the commands.\n";
    return 2;
  }
  if (at == &app) return 0;  // options before any command: CLI11 says what is wrong
  std::vector<std::string> longs;
  for (const CLI::Option* o : at->get_options())
    for (const auto& n : o->get_lnames()) longs.push_back("--" + n);
  for (; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--") break;  // what follows is positional
    if (word.rfind("--", 0) != 0) continue;
    const std::string name = word.substr(0, word.find('='));
    if (std::find(longs.begin(), longs.end(), name) != longs.end()) continue;
    const std::string close = closest(name, longs);
    std::cerr << path << ": unknown option '" << name << "'"
              << (close.empty() ? "" : "; did you mean " + close + "?") << "\n"
              << "Run '" << path << " --help' for its options.\n";
    return 2;
  }
  return 0;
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

  // A word that names no command, or an option the command lacks: name the closest ones
  // instead of CLI11's "A subcommand is required" or "not expected: DIR --max-rms".
  if (const int refused = refuseUnknownWords(app, argc, argv); refused != 0) return refused;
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
