#include "daemon/spancald/demo_rig.hpp"

#include <cstring>
#include <sstream>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "acquire/clock.hpp"
#include "calib/core/error.hpp"
#include "calib/sim/line_session.hpp"

namespace spancal::daemon {

namespace fs = std::filesystem;

namespace {

// Placements [first, first + count) of a simulated rig, renumbered from 0.
RodSimulation placementsOf(const RodSimulation& sim, int first, int count) {
  RodSimulation out = sim;
  out.input.views.clear();
  out.truth.T_base_rod.clear();
  for (TargetView v : sim.input.views)
    if (v.placement >= first && v.placement < first + count) {
      v.placement -= first;
      out.input.views.push_back(v);
    }
  for (const auto& [p, T] : sim.truth.T_base_rod)
    if (p >= first && p < first + count) out.truth.T_base_rod[p - first] = T;
  return out;
}

void loadViews(const Session& s,
               std::map<std::pair<int, int>, std::pair<cv::Mat, std::string>>& m) {
  m.clear();
  for (std::size_t k = 0; k < s.placements.size(); ++k)
    for (const auto& v : s.placements[k].views)
      m[{static_cast<int>(k), s.cameraIndex(v.camera)}] = {loadViewImage(s, v), v.group};
}

}  // namespace

DemoRig::DemoRig(const fs::path& dir, const DemoRigOptions& o) : dir_(dir) {
  const fs::path rendered = dir / "rendered";
  if (o.check_placements < 0) throw InputError("demo rig: check placements must be >= 0");
  method_ = o.method;
  if (o.method == Method::R) {
    RodSimOptions so;
    so.cameras = o.cameras;
    so.placements = o.placements + o.check_placements;
    so.seed = o.seed;
    so.spacing_mm = o.rod_spacing_mm;
    RenderOptions ro;
    ro.seed = o.seed;
    ro.blur_sigma_px = o.blur_sigma_px;
    ro.noise_sigma = o.noise_sigma;
    const RodSimulation sim = simulateRodRig(so);
    writeSimulatedRodSession(rendered, placementsOf(sim, 0, o.placements), ro);
    if (o.check_placements > 0) {
      check_sim_ = placementsOf(sim, o.placements, o.check_placements);
      check_render_ = ro;
      check_render_.seed = o.seed * 7919 + 104729;  // image noise of its own
      renderCheck();
    }
  } else {
    if (o.cameras != 2 && o.cameras != 3)
      throw InputError("demo rig: method L simulates 2 or 3 cameras, not " +
                       std::to_string(o.cameras));
    LineSimConfig c;
    c.cameras = paperRig(o.cameras == 3);
    if (o.cameras == 3) c.target.camera_ranges["cam3"] = {11, 20};  // as cam2, mirrored
    c.placements = o.placements;
    c.seed = o.seed;
    c.centre = SimCentreModel::AreaCentroid;
    c.render_options.noise_sigma = o.noise_sigma;
    c.render_options.blur_sigma_px = o.blur_sigma_px;
    c.render_options.seed = o.seed;
    writeSimulatedLineSession(rendered, c);
    if (o.check_placements > 0) {
      // The same rig (paperRig is fixed), placements of their own: check placement k is for
      // pair 1 + k % (cameras − 1), as the plan's (and so the check plan's) placements are.
      check_line_config_ = c;
      check_line_config_.placements = o.check_placements * (o.cameras - 1);
      check_line_config_.evaluation_placements = 0;
      check_line_config_.seed = o.seed * 7919 + 104729;
      check_line_config_.render = false;  // renderCheck() renders from the (moved) truth
      check_line_config_.render_options.seed = check_line_config_.seed;
      check_line_ = simulateLineSession(check_line_config_);
    }
  }
  session_ = loadSession(rendered);
  truth_ = readGroundTruth(rendered / kGroundTruthFile);
  loadViews(session_, views_);
  if (o.method == Method::L && o.check_placements > 0) renderCheck();
  for (std::size_t i = 0; i < session_.cameras.size(); ++i) {
    auto c = std::make_unique<acquire::fake::FakeCameraControl>();
    c->camera = static_cast<int>(i);
    c->width = session_.cameras[i].intrinsics.width;
    c->height = session_.cameras[i].intrinsics.height;
    c->fill = [this, i](std::uint8_t* data, int w, int h, std::uint64_t) {
      fill(static_cast<int>(i), data, w, h);
    };
    ctl_.push_back(std::move(c));
  }
}

std::string DemoRig::configText(const fs::path& dir, const std::string& extra) const {
  std::ostringstream t;
  t << "# spancald configuration for a rendered rig on in-process fake cameras\n";
  for (const auto& c : session_.cameras)
    t << "[[camera]]\nname = \"" << c.name << "\"\nserial = \"SN-" << c.name
      << "\"\nintrinsics = \"" << (session_.dir / c.intrinsics_file).string() << "\"\n"
      << (c.name == session_.base_camera ? "role = \"base\"\n" : "") << "\n";
  t << "[trigger]\nmode = \"software\"\n\n";
  t << "[gpio]\nbackend = \"pipe\"\ndebounce_ms = 10\n";
  for (const char* in : {"start", "foot_switch", "check"})
    t << "[[gpio.input]]\nrole = \"" << in << "\"\nline = \"" << in << "\"\n";
  int line = 10;
  for (const char* out : {"lamp_ready", "lamp_busy", "lamp_good", "lamp_bad", "buzzer"})
    t << "[[gpio.output]]\nrole = \"" << out << "\"\nline = " << line++ << "\n";
  t << "\n[method]\ntype = \"" << methodName(session_.method) << "\"\n";
  if (session_.method == Method::R) {
    t << "[method.rod]\n";
    for (const auto& g : session_.rod.groups) {
      t << "[[method.rod.group]]\nname = \"" << g.name << "\"\noffset_mm = " << g.offset_mm
        << "\ncameras = [";
      for (std::size_t k = 0; k < g.cameras.size(); ++k)
        t << (k ? ", " : "") << "\"" << g.cameras[k] << "\"";
      t << "]\n";
    }
    t << "\n[plan]\nplacements = " << session_.placements.size() << "\n\n";
  } else {
    const BarTargetConfig& b = session_.bar;
    t << "[method.target]\ntype = \"bar\"\nnum_points = " << b.num_points
      << "\nspacing_mm = " << b.spacing_mm << "\ndiameter_mm = " << b.diameter_mm
      << "\nmarker_diameter_mm = " << b.marker_diameter_mm << "\nmarker_points = [";
    for (std::size_t k = 0; k < b.marker_ids.size(); ++k)
      t << (k ? ", " : "") << b.marker_ids[k] + 1;
    t << "]\n[method.target.camera_ranges]\n";
    for (const auto& [cam, r] : b.camera_ranges)
      t << cam << " = [" << r.first + 1 << ", " << r.last + 1 << "]\n";
    // The placements as rendered: each one seen by the cameras that have a view of it.
    t << "\n[plan]\n";
    for (const auto& p : session_.placements) {
      t << "[[plan.placement]]\ncameras = [";
      for (std::size_t k = 0; k < p.views.size(); ++k)
        t << (k ? ", " : "") << "\"" << p.views[k].camera << "\"";
      t << "]\n";
    }
    t << "\n";
  }
  t << "[control]\nsocket = \"" << (dir / "control.sock").string() << "\"\n\n";
  t << "[output]\ndir = \"" << (dir / "extrinsics").string() << "\"\n\n";
  t << "[sessions]\ndir = \"" << (dir / "sessions").string() << "\"\nkeep = 3\n\n";
  t << "[session]\nconfirm_holdoff_ms = 50\n\n";
  t << extra;
  return t.str();
}

acquire::RigConfig DemoRig::rigConfig(const DaemonConfig& config) const {
  acquire::RigConfig rc;
  for (const auto& c : config.cameras) {
    acquire::CameraConfig cc = c.acquisition;
    cc.roi = acquire::Roi{0, 0, c.intrinsics.width, c.intrinsics.height};
    rc.cameras.push_back(cc);
  }
  rc.trigger = config.trigger;
  // The fakes render inside this process: on a loaded machine a frame can be late.
  rc.sets.window_ns = 500'000'000;
  rc.sets.timeout_ns = 1'500'000'000;
  return rc;
}

std::vector<acquire::CameraOpener> DemoRig::openers() {
  std::vector<acquire::CameraOpener> o;
  for (std::size_t i = 0; i < ctl_.size(); ++i)
    o.push_back(acquire::fake::fake_opener("SN-" + session_.cameras[i].name, ctl_[i].get()));
  return o;
}

void DemoRig::show(int placement, const std::string& group, bool all) {
  std::lock_guard lock(mutex_);
  shown_ = {placement, group, all};
}

void DemoRig::renderCheck() {
  std::map<std::pair<int, int>, std::pair<cv::Mat, std::string>> views;
  if (method_ == Method::R) {
    const fs::path out = dir_ / ("rendered_check_" + std::to_string(check_renders_++));
    const Session s = writeSimulatedRodSession(out, check_sim_, check_render_);
    loadViews(loadSession(out), views);
  } else {
    const BarTarget target(check_line_config_.target);
    for (const auto& pl : check_line_.placements)
      for (const auto& name : pl.cameras)
        for (std::size_t i = 0; i < check_line_.truth.size(); ++i)
          if (check_line_.truth[i].name == name) {
            RenderOptions ro = check_line_config_.render_options;
            ro.seed = check_line_config_.seed * 7919 +
                      static_cast<std::uint64_t>(pl.truth.placement) * 31 + i +
                      static_cast<std::uint64_t>(check_renders_) * 1000003;
            views[{pl.truth.placement, static_cast<int>(i)}] = {
                renderBarImage(
                    target, check_line_.truth[i], pl, ro, check_line_config_.clutter_discs,
                    check_line_config_.seed + static_cast<std::uint64_t>(pl.truth.placement)),
                ""};
          }
    ++check_renders_;
  }
  std::lock_guard lock(mutex_);
  check_views_ = std::move(views);
}

std::vector<Pose> DemoRig::checkTruth() const {
  if (method_ == Method::R) return check_sim_.truth.T_base_cam;
  std::vector<Pose> T;
  for (const auto& c : check_line_.truth) T.push_back(c.T_base_cam);
  return T;
}

void DemoRig::showCheck(int placement, const std::string& group) {
  std::lock_guard lock(mutex_);
  shown_ = {placement, group, false, true};
}

void DemoRig::moveCamera(int camera, const Eigen::Vector3d& dtheta_rad,
                         const Eigen::Vector3d& dt_mm) {
  const bool rod = method_ == Method::R;
  if (rod ? check_sim_.input.views.empty() : check_line_.placements.empty())
    throw InputError("demo rig: moveCamera needs check placements (DemoRigOptions)");
  const int n =
      static_cast<int>(rod ? check_sim_.truth.T_base_cam.size() : check_line_.truth.size());
  if (camera < 0 || camera >= n) throw InputError("demo rig: no camera " + std::to_string(camera));
  Pose& T = rod ? check_sim_.truth.T_base_cam[static_cast<std::size_t>(camera)]
                : check_line_.truth[static_cast<std::size_t>(camera)].T_base_cam;
  if (dtheta_rad.norm() > 0)
    T.linear() = Eigen::AngleAxisd(dtheta_rad.norm(), dtheta_rad.normalized()).toRotationMatrix() *
                 T.linear();
  T.translation() += dt_mm;
  renderCheck();
}

void DemoRig::showNothing() {
  std::lock_guard lock(mutex_);
  shown_ = {};
}

void DemoRig::fill(int camera, std::uint8_t* data, int width, int height) const {
  // Held while copying: moveCamera() may render the check views again meanwhile.
  std::lock_guard lock(mutex_);
  const Shown s = shown_;
  const cv::Mat* view = nullptr;
  if (s.placement >= 0 && !s.check) {
    const auto it = views_.find({s.placement % placements(), camera});
    if (it != views_.end() && (s.all || it->second.second == s.group)) view = &it->second.first;
  } else if (s.placement >= 0) {
    const auto it = check_views_.find({s.placement, camera});
    if (it != check_views_.end() && it->second.second == s.group) view = &it->second.first;
  }
  if (!view || view->type() != CV_8UC1 || view->cols != width || view->rows != height) {
    std::memset(data, 8, static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
    return;
  }
  for (int y = 0; y < height; ++y)
    std::memcpy(data + static_cast<std::ptrdiff_t>(y) * width, view->ptr<std::uint8_t>(y),
                static_cast<std::size_t>(width));
}

bool pressInput(acquire::PipeGpioBackend& pipe, const acquire::GpioController& gpio,
                const std::string& role, std::chrono::milliseconds hold) {
  auto settled = [&](bool level) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (gpio.input_active(role) != level) {
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return true;
  };
  pipe.inject(role, true, acquire::monotonic_ns());
  if (!settled(true)) return false;
  std::this_thread::sleep_for(hold);
  pipe.inject(role, false, acquire::monotonic_ns());
  return settled(false);
}

}  // namespace spancal::daemon
