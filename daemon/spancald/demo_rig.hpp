#pragma once
// A known rig on in-process Aravis fake cameras (acquire/fake_camera.hpp), for the end-to-end
// tests, the latency benchmark and the demo: every camera's view of every placement is rendered
// once (by the method, CalibrationMethod::simulateRig: R's circle grid on a rod, L's bar), and a
// camera's fake delivers its view of the target while the target is where that camera sees it
// (`show`), a blank frame otherwise. Frames go through the real acquisition path (CameraRig,
// triggers, frame sets, RigFrameSource); only the sensor is simulated.
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "acquire/fake_camera.hpp"
#include "acquire/gpio_controller.hpp"
#include "acquire/gpio_pipe_backend.hpp"
#include "acquire/rig.hpp"
#include "calib/io/session.hpp"
#include "calib/sim/rig_simulation.hpp"
#include "calib/sim/rod_session.hpp"
#include "daemon/common/config.hpp"

namespace spancal::daemon {

struct DemoRigOptions {
  Method method = Method::R;
  int cameras = 3;
  int placements = 3;
  std::uint64_t seed = 11;
  double rod_spacing_mm = 2340;  // method R: distance between neighbouring pin groups
  double blur_sigma_px = 0.8;
  double noise_sigma = 2.0;
  // Placements rendered apart from the calibration's (other attitudes, other image noise) for
  // check sessions (docs/check.md): showCheck() shows them. Method L: per camera pair, in the
  // plan's order of pairs (the check plan's, config checkPlan()).
  int check_placements = 0;
  // Method R: free views of the plate per camera (issue 24), rendered where freeViewPoses()
  // puts them (calib/intrinsics/free_view_poses.hpp); the plan asks for them after the
  // placements (configText) and show() shows free view k for plan step placements() + k.
  int free_views_per_camera = 0;
};

class DemoRig {
 public:
  // Renders the rig into `dir`/rendered (a session directory with ground_truth.json). Throws
  // InputError / SolveError when the simulation cannot place the target.
  DemoRig(const std::filesystem::path& dir, const DemoRigOptions& options);
  DemoRig(const DemoRig&) = delete;
  DemoRig& operator=(const DemoRig&) = delete;

  const Session& session() const { return session_; }
  const GroundTruth& truth() const { return truth_; }
  // The plan placement k shows session placement k (as many plan placements as rendered).
  int placements() const { return static_cast<int>(session_.placements.size()); }
  // The rendered free views in plan order: the camera's index and the true plate pose.
  struct FreeView {
    int camera = 0;
    Pose T_cam_target;
    cv::Mat image;
  };
  const std::vector<FreeView>& freeViews() const { return free_views_; }

  // A spancald configuration for this rig: cameras (serial "SN-<name>", the rendered
  // intrinsics), trigger software, GPIO pipe backend (inputs start, foot_switch, check; outputs
  // lamps and buzzer), the method's target and rod or pairs, the plan, and every path under
  // `dir`. `extra` is appended verbatim (e.g. "[gates]\n…").
  std::string configText(const std::filesystem::path& dir, const std::string& extra = {}) const;

  // The rig configuration and fake openers for a loaded configuration (camera i of the
  // configuration is fake camera i; ROI = the intrinsics' image size).
  acquire::RigConfig rigConfig(const DaemonConfig& config) const;
  std::vector<acquire::CameraOpener> openers();

  // What the cameras see from now on: the target at plan placement `placement` where the shot
  // `group` puts it (method R: that pin group; method L: ""). `all` shows every camera its
  // view of the placement (benchmarks: detection on every camera in every shot).
  void show(int placement, const std::string& group, bool all = false);
  void showNothing();
  // The target at check placement `placement` where the shot `group` puts it (the check plan's
  // placement k shows check placement k).
  void showCheck(int placement, const std::string& group);
  // Test seam: the rig bumped after its calibration — camera `camera`'s true pose becomes
  // R = exp([dθ]×)·R, t = t + dt (base coordinates, dθ in rad, dt in mm; the convention of
  // calib/core/extrinsics.hpp), and its check views are rendered again from the moved pose.
  // The calibration's views are not touched. Throws InputError without check placements.
  void moveCamera(int camera, const Eigen::Vector3d& dtheta_rad, const Eigen::Vector3d& dt_mm);
  // The true T_base_cam the check views are rendered from.
  std::vector<Pose> checkTruth() const;

  acquire::fake::FakeCameraControl& camera(int i) { return *ctl_[static_cast<std::size_t>(i)]; }

  // Writes what camera `camera` sees now into a width x height Mono8 image (a blank frame
  // when the target is not where it sees it): for other fakes than the in-process ones
  // (the GigE Vision fakes of the real-process test).
  void fill(int camera, std::uint8_t* data, int width, int height) const;

 private:
  void renderCheck();

  Session session_;
  GroundTruth truth_;
  std::filesystem::path dir_;
  std::unique_ptr<RigSimulation> sim_;  // the method's: the check placements and rig's truth
  int check_renders_ = 0;
  RenderedViews check_views_;
  RenderedViews views_;  // per (placement index in session order, camera index)
  std::vector<FreeView> free_views_;
  std::vector<std::unique_ptr<acquire::fake::FakeCameraControl>> ctl_;
  struct Shown {
    int placement = -1;
    std::string group;
    bool all = false;
    bool check = false;
  };
  mutable std::mutex mutex_;  // guards shown_ and check_views_ (read on the fakes' threads)
  Shown shown_;
};

// One press and release of a pipe-GPIO input as a person makes it: each edge stamped with the
// time it is written (as the kernel stamps real edges), held `hold`, and the next edge only
// after the controller settled the previous one (a release followed within the debounce time
// by a press is one bounce to the debouncer). False when an edge never settled.
bool pressInput(acquire::PipeGpioBackend& pipe, const acquire::GpioController& gpio,
                const std::string& role,
                std::chrono::milliseconds hold = std::chrono::milliseconds(30));

}  // namespace spancal::daemon
