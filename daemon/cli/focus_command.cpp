// spancal focus: a focus and aim helper. Runs the configured cameras free-running and prints,
// per camera and refreshed live, the sharpness figure (edge σ, calib/guidance/image_figures),
// whether the circle-grid target is found (calib/detect) and an exposure hint. `--fake N` runs
// on in-process Aravis fake cameras showing rendered views (camera 0 sharp, camera 1 blurred,
// others no target) so the helper can be tried and tested without hardware.
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <opencv2/core.hpp>

#include "acquire/fake_camera.hpp"
#include "acquire/rig.hpp"
#include "calib/core/error.hpp"
#include "calib/detect/circle_grid_detector.hpp"
#include "calib/guidance/image_figures.hpp"
#include "calib/render/render.hpp"
#include "daemon/cli/commands.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/start_probe.hpp"

namespace spancal::cli {

namespace {

using namespace std::chrono_literals;

struct FocusArgs {
  std::string config;
  int fake = 0;
  int frames = 0;  // 0: until interrupted
  double fps = 5;
};

// Fake cameras with rendered views of the target.
struct FakeCameras {
  std::vector<std::unique_ptr<acquire::fake::FakeCameraControl>> ctl;
  std::vector<cv::Mat> views;
  std::vector<acquire::CameraOpener> openers;
  std::vector<acquire::CameraConfig> configs;

  FakeCameras(int n, const CircleGridTarget& target) {
    constexpr int kW = 640, kH = 480;
    CameraIntrinsics K;
    K.fx = K.fy = 800;
    K.cx = (kW - 1) / 2.0;
    K.cy = (kH - 1) / 2.0;
    K.width = kW;
    K.height = kH;
    const PlanarScene scene = sceneFromCircleGrid(target);
    views.reserve(static_cast<size_t>(n));  // the fill callbacks keep pointers into it
    for (int i = 0; i < n; ++i) {
      RenderOptions ro;
      ro.supersample = 4;
      ro.noise_sigma = 1.0;
      ro.seed = static_cast<uint64_t>(i + 1);
      ro.blur_sigma_px = i == 1 ? 3.0 : 0.6;
      const Pose T = makePose({0.15, -0.1 * i, 0.05 * i}, {-20.0 * i, 10.0, 1300.0});
      views.push_back(i < 2 ? render(K, T, scene, ro) : cv::Mat(kH, kW, CV_8U, cv::Scalar(40)));
      ctl.push_back(std::make_unique<acquire::fake::FakeCameraControl>());
      ctl.back()->camera = i;
      ctl.back()->width = kW;
      ctl.back()->height = kH;
      const cv::Mat* view = &views.back();
      ctl.back()->fill = [view](std::uint8_t* data, int w, int h, std::uint64_t) {
        for (int y = 0; y < h; ++y)
          std::memcpy(data + y * w, view->ptr<std::uint8_t>(y), std::size_t(w));
      };
      acquire::CameraConfig cc;
      cc.label = "fake" + std::to_string(i);
      cc.selector = acquire::CameraSelector::parse("serial:FOCUS" + std::to_string(i));
      cc.roi = acquire::Roi{0, 0, kW, kH};
      configs.push_back(cc);
      openers.push_back(acquire::fake::fake_opener("FOCUS" + std::to_string(i), ctl.back().get()));
    }
  }
};

void printUpdate(int update, double fps, const acquire::FrameSet& set,
                 const std::vector<std::string>& labels, const CircleGridTarget& target, bool tty) {
  if (tty) std::printf("\033[H\033[J");
  std::printf("focus update %d  (%.1f sets/s)%s\n", update, fps, tty ? "  — Ctrl-C to stop" : "");
  std::printf("  %-10s %11s %-16s %12s %10s  %s\n", "camera", "edge σ px", "target", "mean grey",
              "saturated", "exposure");
  for (size_t c = 0; c < labels.size(); ++c) {
    const acquire::Frame& f = set.frames[c];
    if (!f.ok()) {
      std::string why = "no frame";
      for (const auto& m : set.missing)
        if (m.camera == int(c)) why = m.reason;
      std::printf("  %-10s %s\n", labels[c].c_str(), why.c_str());
      continue;
    }
    const int type = f.info().format == acquire::PixelFormat::Mono8 ? CV_8U : CV_16U;
    const cv::Mat img(f.info().height, f.info().width, type,
                      const_cast<std::byte*>(f.bytes().data()), f.stride_bytes());
    const guidance::SharpnessFigure s = guidance::measureSharpness(img);
    const guidance::ExposureFigure e = guidance::measureExposure(img);
    const CircleGridDetection d = detectCircleGrid(img, target);
    char sharp[32], found[64];
    if (s.measurable)
      std::snprintf(sharp, sizeof sharp, "%.2f", s.edge_sigma_px);
    else
      std::snprintf(sharp, sizeof sharp, "-");
    if (d.found())
      std::snprintf(found, sizeof found, "found (%zu)", d.circles.size());
    else
      std::snprintf(found, sizeof found, "not found");
    std::printf("  %-10s %10s %-16s %6.1f (%2.0f%%) %9.2f%%  %s\n", labels[c].c_str(), sharp, found,
                e.mean_grey, 100 * e.mean_fraction, 100 * e.saturated_fraction, e.hint.c_str());
  }
  std::fflush(stdout);
}

}  // namespace

Runner addFocusCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "focus", "Live focus/aim helper: sharpness, target found, exposure per camera");
  auto a = std::make_shared<FocusArgs>();
  cmd->add_option("--config", a->config, "spancald configuration: its cameras and target");
  cmd->add_option("--fake", a->fake, "Use N in-process fake cameras instead (demo, tests)")
      ->check(CLI::Range(1, 8));
  cmd->add_option("--frames", a->frames, "Stop after N updates (default: run until Ctrl-C)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--fps", a->fps, "Free-running frame rate")->check(CLI::Range(0.5, 60.0));
  return [a]() {
    if (a->config.empty() == (a->fake == 0))
      throw InputError("focus: give either --config FILE (the configured cameras) or --fake N");
    CircleGridTargetConfig grid;
    acquire::RigConfig rc;
    std::unique_ptr<FakeCameras> fakes;
    std::vector<acquire::CameraOpener> openers;
    if (!a->config.empty()) {
      const daemon::DaemonConfig cfg = daemon::loadConfig(a->config);
      // While the service runs it holds the cameras: Aravis then refuses their settings with a
      // misleading reason (a pixel format the camera offers), so say who holds them instead.
      if (const int pid = daemon::instanceLockHolder(cfg.output.dir))
        throw InputError("focus: the cameras of " + a->config + " are in use by spancald" +
                         (pid > 0 ? " (pid " + std::to_string(pid) + ")" : std::string()) +
                         ", which holds " + cfg.output.dir.string() +
                         "; stop it first (systemctl stop spancald), then run focus");
      grid = cfg.grid;
      for (const auto& c : cfg.cameras) {
        rc.cameras.push_back(c.acquisition);
        if (rc.cameras.back().label.empty()) rc.cameras.back().label = c.name;
      }
    } else {
      fakes = std::make_unique<FakeCameras>(a->fake, CircleGridTarget(grid));
      rc.cameras = fakes->configs;
      openers = fakes->openers;
    }
    const CircleGridTarget target(grid);
    rc.trigger.mode = acquire::TriggerMode::FreeRunning;
    rc.trigger.free_run_fps = a->fps;
    rc.sets.window_ns = static_cast<std::int64_t>(0.5e9 / a->fps);
    rc.sets.timeout_ns = static_cast<std::int64_t>(2e9 / a->fps) + 200'000'000;
    rc.set_queue_depth = 2;  // a preview wants the newest frames, not every frame
    std::vector<std::string> labels;
    for (const auto& c : rc.cameras) labels.push_back(c.label);
    // The rig logs every camera's accepted settings; printed once here instead, so the live
    // display is not interleaved with log lines.
    spdlog::set_level(spdlog::level::warn);
    acquire::CameraRig rig(rc, openers);
    rig.start();
    for (int i = 0; i < rig.size(); ++i)
      std::printf("%s: %s\n", labels[static_cast<size_t>(i)].c_str(),
                  rig.camera(i).accepted().summary().c_str());
    const bool tty = ::isatty(STDOUT_FILENO) != 0;
    const auto t0 = std::chrono::steady_clock::now();
    int updates = 0, waits = 0;
    while (a->frames == 0 || updates < a->frames) {
      auto set = rig.next_set(2s);
      if (!set) {
        if (++waits >= 5) {
          rig.stop();
          throw InputError("focus: no frames from the cameras for 10 s");
        }
        continue;
      }
      waits = 0;
      ++updates;
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      printUpdate(updates, secs > 0 ? updates / secs : 0, *set, labels, target, tty);
    }
    rig.stop();
    return 0;
  };
}

}  // namespace spancal::cli
