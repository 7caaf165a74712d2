#pragma once
// The paper's two-camera rod rig, rendered (calib/sim), served to a running service by
// SessionFrames with the real detector and solver: the end-to-end tests' rig
// (test_service_e2e.cpp, test_service_review.cpp).
#include <functional>
#include <string>

#include "calib/sim/rod_session.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "service_harness.hpp"
#include "support/temp_dir.hpp"

namespace spancal::testing {

struct Rig {
  TempDir dir;
  Session session;
  GroundTruth truth;
  Rig() {
    RodSimOptions o;
    // The paper's two-camera rig, 3 placements, seed 11: every rendered view shows the whole
    // target (a three-camera seed tried, 5, has a view the detector rightly refuses).
    o.cameras = 2;
    o.placements = 3;
    o.seed = 11;
    const RodSimulation sim = simulateRodRig(o);
    RenderOptions ro;
    ro.seed = 11;
    ro.blur_sigma_px = 0.8;
    ro.noise_sigma = 2.0;
    writeSimulatedRodSession(dir.path() / "rendered", sim, ro);
    session = loadSession(dir.path() / "rendered");
    truth = readGroundTruth(dir.path() / "rendered" / kGroundTruthFile);
  }
  std::string configText(const std::string& gates) const {
    std::string t;
    for (const auto& c : session.cameras)
      t += "[[camera]]\nname = \"" + c.name + "\"\nserial = \"SN-" + c.name +
           "\"\nintrinsics = \"" + (session.dir / c.intrinsics_file).string() + "\"\n" +
           (c.name == session.base_camera ? "role = \"base\"\n" : "") + "\n";
    t += "[gpio]\nbackend = \"pipe\"\n[[gpio.input]]\nrole = \"foot_switch\"\nline = 1\n"
         "[[gpio.output]]\nrole = \"lamp_good\"\nline = 2\n[[gpio.output]]\nrole = "
         "\"lamp_bad\"\nline = 3\n\n";
    t += "[method]\ntype = \"R\"\n[method.rod]\n";
    for (const auto& g : session.rod.groups) {
      t += "[[method.rod.group]]\nname = \"" + g.name +
           "\"\noffset_mm = " + std::to_string(g.offset_mm) + "\ncameras = [";
      for (std::size_t k = 0; k < g.cameras.size(); ++k)
        t += (k ? ", \"" : "\"") + g.cameras[k] + "\"";
      t += "]\n";
    }
    t += "\n[plan]\nplacements = " + std::to_string(session.placements.size()) + "\n\n";
    t += "[gates]\n" + gates + "\n";
    t += "[control]\nsocket = \"" + (dir.path() / "control.sock").string() + "\"\n\n";
    t += "[output]\ndir = \"" + (dir.path() / "out").string() + "\"\n\n";
    t += "[sessions]\ndir = \"" + (dir.path() / "sessions").string() + "\"\nkeep = 2\n\n";
    t += "[session]\nconfirm_holdoff_ms = 50\n";
    return t;
  }
};

inline Running startService(
    const Rig& rig, const std::string& gates, SessionFrames** frames = nullptr,
    const std::function<void(const daemon::DaemonConfig&)>& before_start = {}) {
  daemon::DaemonConfig config =
      daemon::parseConfig(rig.configText(gates), rig.dir.path() / "spancald.toml");
  if (before_start) before_start(config);
  daemon::ServiceParts parts;
  auto f = std::make_unique<SessionFrames>(rig.session);
  if (frames) *frames = f.get();
  parts.frames = std::move(f);
  parts.detector = std::make_unique<daemon::MethodDetector>(config);
  parts.solver = std::make_unique<daemon::MethodSolver>();
  return Running(std::move(config), std::move(parts));
}

}  // namespace spancal::testing
