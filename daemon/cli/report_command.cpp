// spancal report SESSION_DIR: solve the session and write the calibration report (HTML with
// inline SVG plots and images, docs/report.md). The quality gates are the daemon's own
// (daemon/spancald/quality_gates.hpp, limits from --config or the daemon's defaults), so the
// report says what the service would decide.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "calib/core/error.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/report/html_report.hpp"
#include "calib/report/report_builder.hpp"
#include "daemon/cli/commands.hpp"
#include "daemon/spancald/config.hpp"
#include "daemon/spancald/quality_gates.hpp"

namespace spancal::cli {

namespace fs = std::filesystem;

namespace {

struct ReportArgs {
  std::string dir, out, previous, config;
  bool no_leave_one_out = false;
  bool no_images = false;
};

std::string unitOf(const std::string& gate) {
  if (gate.ends_with("_px")) return " px";
  if (gate.ends_with("_mm")) return " mm";
  if (gate.ends_with("_arcsec")) return "″";
  return "";
}

// The daemon's gate evaluation, carried into the report model.
void fillGates(report::CalibrationReport& r, const Session& s, const daemon::QualityGates& g,
               const std::string& source) {
  std::map<std::string, int> views;
  for (const auto& c : r.cameras) views[c.name] = c.views_used;
  std::vector<std::string> names;
  for (const auto& c : s.cameras) names.push_back(c.name);
  daemon::SolveDiagnostics diag;
  diag.leave_one_out_run = r.loo_run;
  diag.leave_one_out_arcsec = r.loo_max_shift_arcsec;
  diag.leave_one_out_mm = r.loo_max_shift_mm;
  const daemon::GateReport gr = daemon::evaluateGates(g, r.solution, views, names, diag);
  for (const auto& c : gr.checks)
    r.gates.push_back(
        {c.gate, c.subject, c.value, c.limit, !c.gate.starts_with("min_"), c.pass, unitOf(c.gate)});
  for (const auto& f : gr.failures)
    if (f.find(" not in the solution") != std::string::npos) {
      r.gates.push_back({"in_solution", f.substr(0, f.find(':')), 0, 1, false, false, ""});
    }
  r.gates_source = source;
}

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
      app.add_subcommand("report", "Solve a session and write its calibration report (HTML)");
  auto a = std::make_shared<ReportArgs>();
  cmd->add_option("SESSION_DIR", a->dir, "Session directory (docs/session-format.md)")->required();
  cmd->add_option("--out", a->out, "Report file (default SESSION_DIR/report.html)");
  cmd->add_option("--previous", a->previous,
                  "Previous extrinsics.json to diff against (default: the newest in "
                  "SESSION_DIR/history/, if any)");
  cmd->add_option("--config", a->config, "spancald configuration whose [gates] to apply");
  cmd->add_flag("--no-leave-one-out", a->no_leave_one_out, "Skip the leave-one-out check");
  cmd->add_flag("--no-images", a->no_images, "Do not embed camera images");
  return [a]() {
    const Session s = loadSession(a->dir);
    report::ReportOptions ro;
    ro.images = !a->no_images;
    report::CalibrationReport r;
    if (s.method == Method::R) {
      RodPipelineOptions o;
      o.leave_one_out = !a->no_leave_one_out;
      ro.centre_model = o.solver.centre_model;
      r = report::buildRodReport(s, solveRodSession(s, o), ro);
    } else {
      LinePipelineOptions o;
      o.leave_one_out = !a->no_leave_one_out;
      r = report::buildLineReport(s, solveLineSession(s, o), ro);
    }
    daemon::QualityGates gates;
    std::string source = "spancald defaults";
    if (!a->config.empty()) {
      gates = daemon::loadConfig(a->config).gates;
      source = a->config;
    }
    fillGates(r, s, gates, source);
    // A daemon session says which revision it committed.
    if (fs::exists(s.dir / "result.json")) {
      const nlohmann::json j =
          nlohmann::json::parse(std::ifstream(s.dir / "result.json"), nullptr, false);
      if (j.is_object() && j.contains("committed_revision") &&
          j["committed_revision"].is_number_integer() && j["committed_revision"].get<int>() > 0) {
        r.committed_revision = j["committed_revision"].get<int>();
        r.committed_source = (s.dir / "result.json").string();
      }
    }
    std::optional<fs::path> prev;
    if (!a->previous.empty())
      prev = fs::path(a->previous);
    else
      prev = newestHistory(s.dir);
    if (prev) {
      ExtrinsicsMetadata meta;
      const ExtrinsicsSolution p = readExtrinsicsJson(*prev, &meta);
      r.previous = report::diffExtrinsics(p, meta, prev->string(), r.solution);
    }
    const fs::path out = a->out.empty() ? s.dir / "report.html" : fs::path(a->out);
    report::writeHtml(out, r);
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
