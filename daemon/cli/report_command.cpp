// spancal report SESSION_DIR: the calibration report (HTML with inline SVG plots and images,
// docs/report.md) of a session, built from its solve's result record (solution.json, written by
// `spancal solve` and the service); a session without one is solved here, and says so. The quality
// gates are the daemon's own (daemon/common/quality_gates.hpp, limits from --config or the
// daemon's defaults), so the report says what the service would decide.
#include <cstdio>
#include <filesystem>
#include <optional>

#include "calib/controller/calibration_method.hpp"

#include "daemon/cli/commands.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/session_report.hpp"

namespace spancal::cli {

namespace fs = std::filesystem;

namespace {

struct ReportArgs {
  std::string dir, out, previous, config;
  bool no_leave_one_out = false;
  bool no_images = false;
};

// The newest history/rNNNNNN.json in the session directory, if any.
std::optional<fs::path> newestHistory(const fs::path& dir) {
  std::error_code ec;
  std::optional<fs::path> best;
  for (const auto& e : fs::directory_iterator(dir / "history", ec))
    if (e.path().extension() == ".json" && (!best || e.path().filename() > best->filename()))
      best = e.path();
  return best;
}

}  // namespace

Runner addReportCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("report",
                         "Write a solved session's calibration report (HTML; solves a session "
                         "without its solution.json)");
  auto a = std::make_shared<ReportArgs>();
  cmd->add_option("SESSION_DIR", a->dir, "Session directory (docs/session-format.md)")->required();
  cmd->add_option("--out", a->out, "Report file (default SESSION_DIR/report.html)");
  cmd->add_option("--previous", a->previous,
                  "Previous calibration to diff against: a committed revision (its folder, a "
                  "file in it, or spancald's [output] dir), read from its result record "
                  "(default: the newest SESSION_DIR/history/rNNNNNN.json, if any)");
  cmd->add_option("--config", a->config, "spancald configuration whose [gates] to apply");
  cmd->add_flag("--no-leave-one-out", a->no_leave_one_out,
                "Skip the leave-one-out check when the session must be solved");
  cmd->add_flag("--no-images", a->no_images, "Do not embed camera images");
  return [a]() {
    daemon::SessionReportOptions o;
    o.images = !a->no_images;
    o.out = a->out;
    if (!a->config.empty()) {
      o.gates = daemon::loadConfig(a->config).gates;
      o.gates_source = a->config;
    }
    if (!a->previous.empty())
      o.previous = fs::path(a->previous);
    else
      o.previous = newestHistory(a->dir);
    const Session s = loadSession(a->dir);
    std::string why;
    std::optional<ResultRecord> rec = daemon::solvedRecord(s, &why);
    if (!rec) {
      // Not silent: solving takes the solve's time (method L: seconds) where reading takes ms.
      std::fprintf(stderr, "%s: solving the session\n", why.c_str());
      CalibrationOptions co;
      co.leave_one_out = !a->no_leave_one_out;
      rec = calibrateSession(s, co).record;
    }
    const report::CalibrationReport r = daemon::writeSessionReport(s, *rec, o);
    const fs::path out = a->out.empty() ? fs::path(a->dir) / "report.html" : fs::path(a->out);
    std::printf("quality gates: %s\n", r.gatesPass() ? "pass" : "FAIL");
    for (const auto& g : r.gates)
      if (!g.pass)
        std::printf("  %s %s: %.4g%s (limit %.4g%s)\n", g.subject.c_str(), g.gate.c_str(), g.value,
                    g.unit.c_str(), g.limit, g.unit.c_str());
    std::printf("fit rms %.4f px over %d views (%d refused)\nwrote %s\n", r.fit_rms_px,
                r.views_used, r.views_refused, out.c_str());
    return 0;
  };
}

}  // namespace spancal::cli
