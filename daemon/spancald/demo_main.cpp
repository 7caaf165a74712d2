// spancald-demo: the calibration service, in process, on Aravis fake cameras rendering a
// known rig, driven by a scripted GPIO sequence through a whole session to a committed
// extrinsics file; then the error of every camera against the rig it rendered.
//
//   spancald-demo [--out out/demo-daemon] [--method R|L] [--cameras 3] [--placements 3]
//                 [--seed N]
// Everything lives under --out (no /run, no /var, no systemd needed): the rendered rig, the
// configuration the service loads, its control socket, the committed extrinsics with their
// history, and the session record (re-solvable with `spancal solve`).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "acquire/gpio_pipe_backend.hpp"
#include "calib/core/error.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "daemon/spancald/demo_rig.hpp"
#include "daemon/spancald/notify.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "daemon/spancald/service.hpp"

namespace {

using namespace spancal;
using namespace spancal::daemon;
using nlohmann::json;
namespace fs = std::filesystem;

json status(Service& s) { return s.request({{"cmd", "status"}})["status"]; }

// Polls the status until `pred`, or gives up after `seconds`.
json waitStatus(Service& s, const std::function<bool(const json&)>& pred, int seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  json st = status(s);
  while (!pred(st) && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    st = status(s);
  }
  return st;
}

int run(const fs::path& out, const DemoRigOptions& o) {
  if (fs::exists(out) && !fs::is_empty(out))
    throw InputError(out.string() + ": exists and is not empty (remove it or give another --out)");
  fs::create_directories(out);
  const fs::path dir = fs::absolute(out);
  std::cout << "spancald demo: rendering a known rig (method " << methodName(o.method) << ", "
            << o.cameras << " cameras, " << o.placements << " placements) into " << dir.string()
            << "/rendered" << std::endl;
  DemoRig rig(dir, o);
  const fs::path config_file = dir / "spancald.toml";
  std::ofstream(config_file) << rig.configText(dir);
  const DaemonConfig config = loadConfig(config_file);  // the service's own loader and checks

  auto backend = std::make_unique<acquire::PipeGpioBackend>(config.gpio);
  acquire::PipeGpioBackend& pipe = *backend;
  acquire::GpioController gpio(config.gpio, std::move(backend));
  std::vector<std::string> names;
  for (const auto& c : config.cameras) names.push_back(c.name);
  ServiceParts parts;
  parts.frames = std::make_unique<RigFrameSource>(rig.rigConfig(config), names,
                                                  config.behaviour.frame_timeout, rig.openers());
  parts.detector = makeDetector(config);
  parts.solver = makeSolver(config);
  parts.gpio = &gpio;
  Service service(config, std::move(parts));
  service.start();

  // The operator's part, scripted: the start button, then for each prompt the target is put
  // where the service asks (the fakes now render it there) and the foot switch pressed.
  if (!pressInput(pipe, gpio, "start")) throw InputError("GPIO start input did not settle");
  json st = waitStatus(
      service, [](const json& j) { return j["phase"] != "idle"; }, 10);
  if (st["phase"] == "idle") {
    std::cerr << "the session did not start: " << st["message"] << "\n";
    return 1;
  }
  // The rendered placements are fixed by the seed: a shot the service refuses (too close to an
  // earlier one, too oblique…) is refused again when pressed again, so after a few refusals of
  // one shot the demo stops and says why instead of pressing on.
  constexpr int kMaxRefusals = 3;
  std::pair<int, int> shot{-1, -1};
  int refusals = 0;
  for (int guard = 0; guard < 1000; ++guard) {
    st = waitStatus(
        service, [](const json& j) { return j["phase"] != "capturing"; }, 60);
    if (st["phase"] != "waiting-confirm") break;
    const std::pair<int, int> now{st["placement"].get<int>(), st["shot"].get<int>()};
    refusals = now == shot ? refusals + 1 : 0;
    shot = now;
    if (refusals >= kMaxRefusals) {
      service.stop();
      std::cerr << "spancald demo: placement " << now.first << " shot " << now.second
                << " was refused " << refusals << " times: " << st["message"].get<std::string>()
                << "\nthe rendered placements of this seed do not satisfy the service's "
                   "guidance; try another --seed or another --placements\n";
      return 1;
    }
    rig.show(now.first - 1, st["group"].get<std::string>());
    const std::string before = st["message"];
    std::this_thread::sleep_for(std::chrono::milliseconds(60));  // past the bounce hold-off
    if (!pressInput(pipe, gpio, "foot_switch")) throw InputError("GPIO foot switch did not settle");
    // The press is taken once the shot is captured (phase "capturing") or judged; a capture
    // faster than this poll is caught by the 10 s bound, not waited on for a minute.
    waitStatus(
        service,
        [&](const json& j) { return j["phase"] != "waiting-confirm" || j["message"] != before; },
        10);
  }
  st = waitStatus(
      service, [](const json& j) { return j["phase"] == "idle"; }, 300);
  service.stop();
  if (!st["committed"].is_object() || st["phase"] != "idle") {
    std::cerr << "spancald demo: nothing committed: " << st["message"] << "\n";
    return 1;
  }

  const fs::path file = config.output.dir / kExtrinsicsJson;
  // The committed revision's result record, as every consumer reads it.
  const CommittedResult committed = readCommittedResult(resolveRevisionDir(config.output.dir));
  const ExtrinsicsSolution& got = committed.record.solution;
  std::cout << "\ncommitted revision " << st["committed"]["revision"] << " of session "
            << st["committed"]["session_id"].get<std::string>() << ": " << file.string() << " (and "
            << kExtrinsicsYaml << ")\n"
            << "session record: "
            << (config.sessions.dir / st["committed"]["session_id"].get<std::string>()).string()
            << "\nreport (open in a browser): "
            << (config.sessions.dir / st["committed"]["session_id"].get<std::string>() /
                "report.html")
                   .string()
            << "\n\nerror against the rendered rig (base camera " << got.base_camera << "):\n";
  bool ok = true;
  const GroundTruth& truth = rig.truth();
  for (std::size_t k = 0; k < truth.cameras.size(); ++k) {
    if (truth.cameras[k] == got.base_camera) continue;
    const CameraExtrinsics* e = nullptr;
    for (const auto& c : got.cameras)
      if (c.camera == truth.cameras[k]) e = &c;
    if (!e) {
      std::cout << "  " << truth.cameras[k] << ": missing from the committed file\n";
      ok = false;
      continue;
    }
    const PoseDifference d = poseDifference(truth.T_base_cam[k], e->T_base_cam);
    const CameraSigma sigma = cameraSigma(*e);  // what the gates judged (docs/conventions.md)
    std::printf("  %s: %.4f mm, %.2f arcsec   (predicted 1σ %.4f mm, %.2f arcsec; |t| %.1f mm)\n",
                e->camera.c_str(), d.translation_mm, d.rotation_arcsec, sigma.translation_mm,
                sigma.rotation_arcsec, truth.T_base_cam[k].translation().norm());
    ok = ok && d.translation_mm < 1.0 && d.rotation_arcsec < 60.0;
  }
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spancald-demo: the calibration service on fake cameras rendering a known rig"};
  std::string out = "out/demo-daemon", method = allMethodTraits().front().name, level = "info";
  DemoRigOptions o;
  app.add_option("--out", out, "folder for everything the demo writes (must be empty)");
  std::string methods;
  for (const auto& m : allMethodTraits())
    methods += std::string(methods.empty() ? "" : " or ") + m.name + " (" + m.description + ")";
  app.add_option("--method", method, methods)->check(CLI::IsMember(methodNames()));
  app.add_option("--cameras", o.cameras, "cameras (R: 2..6; L: 2 or 3)")->check(CLI::Range(2, 6));
  app.add_option("--placements", o.placements, "placements of the rod or the bar")
      ->check(CLI::Range(1, 60));
  app.add_option("--seed", o.seed, "seed of the rig, the placements and the image noise");
  app.add_option("--log-level", level, "trace, debug, info, warn, error");
  CLI11_PARSE(app, argc, argv);
  // The method's rendered rig unless the command line says otherwise (calib/core/method.hpp).
  const MethodTraits& traits = *methodByName(method);
  o.method = traits.method;
  if (!app.count("--placements")) o.placements = traits.demo_placements;
  if (!app.count("--seed")) o.seed = traits.demo_seed;
  setupLogging(level);
  try {
    return run(out, o);
  } catch (const std::exception& e) {
    std::cerr << "spancald demo: " << e.what() << "\n";
    return 1;
  }
}
