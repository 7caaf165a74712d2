// Time from the last confirming input of a session to its committed revision, through the real
// service (issue 20): the last foot-switch edge injected into the pipe GPIO backend -> capture
// and detection of the last shot -> the machine's verdict -> the session recorded (images and
// session.json written) -> the method's solve, leave-one-out and gates -> the atomic commit ->
// the "ended" event a watching client receives. Cameras: in-process Aravis fakes delivering a
// rendered rig (daemon/spancald/demo_rig.hpp), the demo's plan, auto-commit.
//
// A/B in one run: "handed over" is the service as built (the solve takes the detections made
// shot by shot); "re-detected" plugs a solver that ignores them and reads and detects every
// recorded image again (detectSession, what the service did before issue 20). Sessions
// alternate between the two.
//
//   bench_commit_latency [--method R|L] [--cameras 4] [--placements 5] [--sessions 6]
// Prints the median and each session's latency for both, and exits 1 when a session did not
// commit or the two solutions differ.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "acquire/clock.hpp"
#include "acquire/gpio_pipe_backend.hpp"
#include "calib/controller/calibration_method.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "daemon/control_client.hpp"
#include "daemon/spancald/demo_rig.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "daemon/spancald/service.hpp"
#include "support/temp_dir.hpp"

namespace {

using namespace spancal;
using namespace spancal::daemon;
using nlohmann::json;

// The service before issue 20: every recorded image read and detected again for the solve.
class RedetectingSolver final : public SessionSolver {
 public:
  SolveOutcome solve(const Session& session, const SessionDetections& /*live*/) const override {
    const CalibrationMethod& m = calibrationMethod(session.method);
    SessionDetections again;
    try {
      again = detectSession(session, *m.detector({session.grid, session.bar}),
                            sessionCameraModels(session));
    } catch (const std::exception& e) {
      SolveOutcome o;
      o.error = e.what();
      return o;
    }
    return inner_.solve(session, again);
  }

 private:
  MethodSolver inner_;
};

bool waitFor(const std::function<bool()>& pred, int ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return true;
}

// The service's status (the reply's "status" object).
std::optional<json> status(spancal::testing::ControlClient& c) {
  const auto line = c.request(R"({"cmd":"status"})");
  if (!line) return std::nullopt;
  const json reply = json::parse(*line);
  if (!reply.contains("status")) return std::nullopt;
  return reply["status"];
}

struct SessionTime {
  double ms = 0;          // last confirm edge -> "ended" (committed)
  double after_shot = 0;  // the last shot's verdict -> "ended"
  ExtrinsicsSolution committed;
};

// One whole session on a fresh service; nullopt (with the reason on stderr) when it did not
// commit.
std::optional<SessionTime> runSession(DemoRig& rig, const DaemonConfig& config, bool redetect) {
  auto backend = std::make_unique<acquire::PipeGpioBackend>(config.gpio);
  acquire::PipeGpioBackend* pipe = backend.get();
  acquire::GpioController gpio(config.gpio, std::move(backend));
  std::vector<std::string> names;
  for (const auto& c : config.cameras) names.push_back(c.name);
  ServiceParts parts;
  auto frames = std::make_unique<RigFrameSource>(rig.rigConfig(config), names,
                                                 std::chrono::milliseconds(5000), rig.openers());
  if (!frames->running()) {
    std::fprintf(stderr, "the fake cameras did not start\n");
    return std::nullopt;
  }
  parts.frames = std::move(frames);
  parts.detector = makeDetector(config);
  if (redetect)
    parts.solver = std::make_unique<RedetectingSolver>();
  else
    parts.solver = makeSolver(config);
  parts.gpio = &gpio;
  Service service(config, std::move(parts));
  service.start();
  spancal::testing::ControlClient watch(config.control.socket.string());
  spancal::testing::ControlClient ctl(config.control.socket.string());
  watch.request(R"({"cmd":"watch"})");
  const auto started = ctl.request(R"({"cmd":"start"})");
  if (!started || !json::parse(*started)["ok"].get<bool>()) {
    std::fprintf(stderr, "start refused: %s\n", started ? started->c_str() : "(no answer)");
    return std::nullopt;
  }
  SessionTime t;
  std::int64_t last_edge = 0, last_verdict = 0;
  for (int guard = 0; guard < 200; ++guard) {
    std::optional<json> s;
    if (!waitFor(
            [&] {
              s = status(ctl);
              return s && (*s)["phase"] != "capturing";
            },
            30000))
      break;
    if (std::getenv("BENCH_DEBUG")) std::fprintf(stderr, "status %s\n", s->dump().c_str());
    if ((*s)["phase"] != "waiting-confirm") break;
    rig.show((*s)["placement"].get<int>() - 1, (*s)["group"].get<std::string>());
    std::this_thread::sleep_for(std::chrono::milliseconds(60));  // past the confirm hold-off
    last_edge = acquire::monotonic_ns();
    pipe->inject("foot_switch", true, last_edge);
    std::optional<json> shot;
    while (auto line = watch.line(30000)) {
      const json e = json::parse(*line);
      if (e.value("event", "") == "shot") {
        shot = e;
        break;
      }
    }
    last_verdict = acquire::monotonic_ns();
    if (!shot || !shot->value("accepted", false)) {
      std::fprintf(stderr, "shot not accepted: %s\n", shot ? shot->dump().c_str() : "(none)");
      return std::nullopt;
    }
    if (!waitFor([&] { return gpio.input_active("foot_switch"); }, 5000)) return std::nullopt;
    pipe->inject("foot_switch", false, acquire::monotonic_ns());
    if (!waitFor([&] { return !gpio.input_active("foot_switch"); }, 5000)) return std::nullopt;
  }
  std::optional<json> ended;
  while (auto line = watch.line(120000)) {
    const json e = json::parse(*line);
    if (std::getenv("BENCH_DEBUG")) std::fprintf(stderr, "event %s\n", line->c_str());
    if (e.value("event", "") == "ended") {
      ended = e;
      break;
    }
  }
  const std::int64_t done = acquire::monotonic_ns();
  service.stop();
  if (!ended || ended->value("outcome", "") != "committed") {
    std::fprintf(stderr, "session did not commit: %s\n", ended ? ended->dump().c_str() : "(none)");
    return std::nullopt;
  }
  t.ms = double(done - last_edge) / 1e6;
  t.after_shot = double(done - last_verdict) / 1e6;
  t.committed = readExtrinsicsJson(config.output.dir / kExtrinsicsJson);
  return t;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int cameras = 4, placements = 5, sessions = 6;
  Method method = Method::R;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--cameras") cameras = std::atoi(argv[i + 1]);
    if (a == "--placements") placements = std::atoi(argv[i + 1]);
    if (a == "--sessions") sessions = std::atoi(argv[i + 1]);
    if (a == "--method") method = std::strcmp(argv[i + 1], "L") == 0 ? Method::L : Method::R;
  }
  spdlog::set_level(spdlog::level::warn);
  spancal::testing::TempDir dir;
  DemoRigOptions o;
  o.method = method;
  o.cameras = cameras;
  o.placements = placements;
  std::printf("rendering method %s, %d cameras x %d placements ...\n", methodName(method).c_str(),
              cameras, placements);
  DemoRig rig(dir.path(), o);
  const DaemonConfig config = parseConfig(rig.configText(dir.path()), dir.path() / "spancald.toml");
  std::vector<double> handed, again, handed_tail, again_tail;
  std::optional<ExtrinsicsSolution> first_handed, first_again;
  for (int k = 0; k < 2 * sessions; ++k) {
    const bool redetect = k % 2 == 1;
    const auto t = runSession(rig, config, redetect);
    if (!t) return 1;
    (redetect ? again : handed).push_back(t->ms);
    (redetect ? again_tail : handed_tail).push_back(t->after_shot);
    (redetect ? first_again : first_handed) = t->committed;
    std::printf(
        "  session %2d %-12s last confirm -> committed %8.1f ms (after the verdict %8.1f)\n", k + 1,
        redetect ? "re-detected" : "handed over", t->ms, t->after_shot);
  }
  double load[3] = {0, 0, 0};
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf %lf %lf", &load[0], &load[1], &load[2]) != 3) load[0] = -1;
    std::fclose(f);
  }
  std::printf("method %s, %d cameras x %d placements, %d sessions each (load %.2f %.2f %.2f):\n",
              methodName(method).c_str(), cameras, placements, sessions, load[0], load[1], load[2]);
  std::printf("  handed over: median %.1f ms (after the last verdict %.1f ms)\n", median(handed),
              median(handed_tail));
  std::printf("  re-detected: median %.1f ms (after the last verdict %.1f ms)\n", median(again),
              median(again_tail));
  // Same images, same detector: the two must commit the same calibration.
  double worst_mm = 0;
  for (std::size_t c = 0; c < first_handed->cameras.size(); ++c)
    worst_mm = std::max(worst_mm, poseDifference(first_handed->cameras[c].T_base_cam,
                                                 first_again->cameras[c].T_base_cam)
                                      .translation_mm);
  std::printf("  largest difference between the two committed calibrations: %.3g mm\n", worst_mm);
  return worst_mm < 1e-9 ? 0 : 1;
}
