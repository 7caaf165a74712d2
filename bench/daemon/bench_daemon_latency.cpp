// Latency from the confirming input to the placement's accept/reject, through the real service
// path: a foot-switch edge injected into the pipe GPIO backend (stamped with the time it is
// written, as the kernel stamps a real edge) -> debounce -> service thread -> CameraRig software
// trigger of every camera -> frame set -> detection of the circle grid in every camera (one
// task per camera, off the acquisition thread) -> the machine's verdict -> the "shot" event a
// watching client receives on the control socket. The cameras are in-process Aravis fakes at
// 1282x1026 delivering rendered views (daemon/spancald/demo_rig.hpp), every camera sees the
// target in every shot. Requirement (issue 5): < 300 ms with 4 cameras.
//
//   bench_daemon_latency [--cameras 4] [--shots 60] [--debounce-ms 10] [--seed 1]
// Prints p50 / p99 / max of the confirm->verdict latency and of its parts, and exits 1 when
// p99 is 300 ms or more.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "acquire/clock.hpp"
#include "acquire/gpio_pipe_backend.hpp"
#include "daemon/control_client.hpp"
#include "daemon/spancald/demo_rig.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "daemon/spancald/service.hpp"
#include "support/temp_dir.hpp"

namespace {

using namespace spancal;
using namespace spancal::daemon;
using nlohmann::json;

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

bool waitFor(const std::function<bool()>& pred, int ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  int cameras = 4, shots = 60, debounce_ms = 10, seed = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--cameras") cameras = std::atoi(argv[i + 1]);
    if (a == "--shots") shots = std::atoi(argv[i + 1]);
    if (a == "--debounce-ms") debounce_ms = std::atoi(argv[i + 1]);
    if (a == "--seed") seed = std::atoi(argv[i + 1]);
  }
  spdlog::set_level(spdlog::level::warn);
  spancal::testing::TempDir dir;
  DemoRigOptions o;
  o.cameras = cameras;
  o.placements = 4;
  o.seed = static_cast<std::uint64_t>(seed);
  std::printf("rendering %d cameras x %d placements at 1282x1026 ...\n", cameras, o.placements);
  DemoRig rig(dir.path(), o);
  DaemonConfig config = parseConfig(rig.configText(dir.path()), dir.path() / "spancald.toml");
  // Every shot is seen by every camera: one pin group holding all of them, `shots` placements
  // (the session is aborted after the last measured shot, never solved).
  std::vector<std::string> names;
  for (const auto& c : config.cameras) names.push_back(c.name);
  config.plan.assign(static_cast<std::size_t>(shots),
                     PlanPlacement{"attitude {k} of {n}", {PlanShot{"A", names}}});
  for (auto& in : config.gpio.inputs) in.debounce = std::chrono::milliseconds(debounce_ms);
  // The rig shows its 4 placements in turn, so from the fifth shot on a pose repeats: the
  // guidance still judges every shot (its cost is measured) but only warns of "too close".
  config.guidance.warn_only = {guidance::FindingKind::TooClose};

  auto backend = std::make_unique<acquire::PipeGpioBackend>(config.gpio);
  acquire::PipeGpioBackend* pipe = backend.get();
  acquire::GpioController gpio(config.gpio, std::move(backend));
  ServiceParts parts;
  auto frames = std::make_unique<RigFrameSource>(rig.rigConfig(config), names,
                                                 std::chrono::milliseconds(5000), rig.openers());
  if (!frames->running()) {
    std::fprintf(stderr, "the fake cameras did not start\n");
    return 2;
  }
  parts.frames = std::move(frames);
  parts.detector = makeDetector(config);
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
    return 2;
  }
  std::vector<double> total, accepted_ms;
  int rejected = 0;
  for (int k = 0; k < shots; ++k) {
    rig.show(k, "A", true);
    const std::int64_t t0 = acquire::monotonic_ns();
    pipe->inject("foot_switch", true, t0);
    // The verdict: the next "shot" event on the watching connection.
    std::optional<json> shot;
    while (auto line = watch.line(10000)) {
      const json e = json::parse(*line);
      if (e.value("event", "") == "shot") {
        shot = e;
        break;
      }
    }
    const std::int64_t t1 = acquire::monotonic_ns();
    if (!shot) {
      std::fprintf(stderr, "shot %d: no verdict within 10 s\n", k + 1);
      return 2;
    }
    const double ms = double(t1 - t0) / 1e6;
    total.push_back(ms);
    if (shot->value("accepted", false))
      accepted_ms.push_back(ms);
    else
      ++rejected;
    if (!waitFor([&] { return gpio.input_active("foot_switch"); }, 5000)) return 2;
    pipe->inject("foot_switch", false, acquire::monotonic_ns());
    if (!waitFor([&] { return !gpio.input_active("foot_switch"); }, 5000)) return 2;
    std::this_thread::sleep_for(std::chrono::milliseconds(60));  // past the 50 ms hold-off
  }
  ctl.request(R"({"cmd":"abort"})");
  service.stop();

  std::printf(
      "confirm (GPIO edge) -> accept/reject, %d cameras at %dx%d, detection in every "
      "camera, %d shots (%d rejected), debounce %d ms included:\n",
      cameras, config.cameras[0].intrinsics.width, config.cameras[0].intrinsics.height, shots,
      rejected, debounce_ms);
  std::printf("  p50 %.1f ms   p99 %.1f ms   max %.1f ms\n", percentile(total, 0.5),
              percentile(total, 0.99), percentile(total, 1.0));
  const bool pass = percentile(total, 0.99) < 300.0;
  std::printf("requirement p99 < 300 ms: %s\n", pass ? "met" : "NOT met");
  return pass && rejected == 0 ? 0 : 1;
}
