#include "daemon/spancald/demo_rig.hpp"

#include <cstring>
#include <sstream>
#include <thread>

#include <toml++/toml.h>
#include <opencv2/imgcodecs.hpp>

#include "acquire/clock.hpp"
#include "calib/controller/calibration_method.hpp"
#include "calib/core/error.hpp"
#include "calib/intrinsics/free_view_poses.hpp"
#include "calib/io/method_parts.hpp"
#include "calib/render/render.hpp"

namespace spancal::daemon {

namespace fs = std::filesystem;

namespace {

void loadViews(const Session& s, RenderedViews& m) {
  m.clear();
  for (std::size_t k = 0; k < s.placements.size(); ++k)
    for (const auto& v : s.placements[k].views)
      m[{static_cast<int>(k), s.cameraIndex(v.camera)}] = {loadViewImage(s, v), v.group};
}

// JSON as TOML (same keys): an array of objects becomes an array of tables ([[a.b]]).
toml::array tomlArray(const nlohmann::json& j);
toml::table tomlTable(const nlohmann::json& j);

template <class Put>
void tomlValue(const nlohmann::json& v, Put&& put) {
  if (v.is_object())
    put(tomlTable(v));
  else if (v.is_array())
    put(tomlArray(v));
  else if (v.is_string())
    put(v.get<std::string>());
  else if (v.is_boolean())
    put(v.get<bool>());
  else if (v.is_number_integer() || v.is_number_unsigned())
    put(v.get<std::int64_t>());
  else if (v.is_number_float())
    put(v.get<double>());
  else
    throw InputError("demo rig: no TOML value for " + v.dump());
}

toml::array tomlArray(const nlohmann::json& j) {
  toml::array a;
  for (const auto& v : j) tomlValue(v, [&](auto&& x) { a.push_back(std::move(x)); });
  return a;
}

toml::table tomlTable(const nlohmann::json& j) {
  toml::table t;
  for (const auto& item : j.items())
    tomlValue(item.value(), [&](auto&& x) { t.insert(item.key(), std::move(x)); });
  return t;
}

}  // namespace

DemoRig::DemoRig(const fs::path& dir, const DemoRigOptions& o) : dir_(dir) {
  const fs::path rendered = dir / "rendered";
  if (o.check_placements < 0) throw InputError("demo rig: check placements must be >= 0");
  RigSimOptions so;
  so.cameras = o.cameras;
  so.placements = o.placements;
  so.check_placements = o.check_placements;
  so.seed = o.seed;
  so.rod_spacing_mm = o.rod_spacing_mm;
  so.blur_sigma_px = o.blur_sigma_px;
  so.noise_sigma = o.noise_sigma;
  sim_ = calibrationMethod(o.method).simulateRig(rendered, so);
  if (sim_->hasCheck()) renderCheck();
  session_ = loadSession(rendered);
  truth_ = readGroundTruth(rendered / kGroundTruthFile);
  loadViews(session_, views_);
  if (o.free_views_per_camera > 0) {
    if (o.method != Method::R)
      throw InputError("demo rig: free views are method R's (the circle grid)");
    const CircleGridTarget target(session_.grid);
    const PlanarScene scene = sceneFromCircleGrid(target);
    RenderOptions ro;
    ro.blur_sigma_px = o.blur_sigma_px;
    ro.noise_sigma = o.noise_sigma;
    for (std::size_t i = 0; i < session_.cameras.size(); ++i) {
      const CameraIntrinsics& K = session_.cameras[i].intrinsics;  // the rendered truth
      FreeViewPoseOptions po;
      po.seed = o.seed * 31u + i;
      for (const Pose& T : freeViewPoses(K, target, o.free_views_per_camera, po)) {
        ro.seed = o.seed * 7919u + 1000u * i + free_views_.size();
        free_views_.push_back({static_cast<int>(i), T, render(K, T, scene, ro)});
      }
    }
  }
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
  // The method's part of the file ([method], [plan]) from the recorded session, written as
  // TOML by toml++.
  const nlohmann::json parts =
      spec::visitMethod(session_.method, [&](auto p) { return p.configOf(session_); });
  toml::table method = tomlTable(parts.at("method"));
  method.insert("type", methodName(session_.method));
  toml::table doc;
  doc.insert("method", std::move(method));
  toml::table plan = tomlTable(parts.at("plan"));
  if (!free_views_.empty()) {
    toml::table free;
    for (const auto& c : session_.cameras)
      free.insert(c.name, static_cast<std::int64_t>(free_views_.size() / session_.cameras.size()));
    plan.insert("free_views", std::move(free));
  }
  doc.insert("plan", std::move(plan));
  // Written as the rest of the file: double-quoted strings, no indentation.
  t << "\n" << toml::toml_formatter(doc, toml::format_flags::allow_unicode_strings) << "\n\n";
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
  RenderedViews views = sim_->renderCheck(dir_, check_renders_++);
  std::lock_guard lock(mutex_);
  check_views_ = std::move(views);
}

std::vector<Pose> DemoRig::checkTruth() const { return sim_->checkTruth(); }

void DemoRig::showCheck(int placement, const std::string& group) {
  std::lock_guard lock(mutex_);
  shown_ = {placement, group, false, true};
}

void DemoRig::moveCamera(int camera, const Eigen::Vector3d& dtheta_rad,
                         const Eigen::Vector3d& dt_mm) {
  const std::vector<Pose> truth = sim_->checkTruth();
  if (truth.empty())
    throw InputError("demo rig: moveCamera needs check placements (DemoRigOptions)");
  const int n = static_cast<int>(truth.size());
  if (camera < 0 || camera >= n) throw InputError("demo rig: no camera " + std::to_string(camera));
  Pose T = truth[static_cast<std::size_t>(camera)];
  if (dtheta_rad.norm() > 0)
    T.linear() = Eigen::AngleAxisd(dtheta_rad.norm(), dtheta_rad.normalized()).toRotationMatrix() *
                 T.linear();
  T.translation() += dt_mm;
  sim_->setCheckTruth(camera, T);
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
  const int free = s.placement - placements();  // plan steps after the placements: free views
  if (!s.check && free >= 0 && free < static_cast<int>(free_views_.size())) {
    if (free_views_[static_cast<std::size_t>(free)].camera == camera)
      view = &free_views_[static_cast<std::size_t>(free)].image;
  } else if (s.placement >= 0 && !s.check) {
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
