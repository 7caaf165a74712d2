#include "daemon/common/config.hpp"

#include <grp.h>
#include <pwd.h>

#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "acquire/errors.hpp"
#include "calib/controller/calibration_method.hpp"
#include "calib/core/error.hpp"
#include "calib/io/input_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/method_parts.hpp"
#include "calib/io/spec_reader.hpp"
#include "calib/target/bar_target.hpp"
#include "daemon/common/check_run.hpp"
#include "daemon/common/config_checks.hpp"
#include "daemon/common/input_role.hpp"
#include "daemon/common/toml_node.hpp"

namespace spancal::daemon {

namespace {

namespace fs = std::filesystem;

// Upper bounds of settings with no natural one: each far above any real rig, low enough that a
// slip (a unit, a digit too many) is refused at load instead of sizing buffers or waits.
constexpr double kMaxExposureUs = 10'000'000;  // 10 s
constexpr int kMaxPacketSize = 9216;           // bytes: the largest Ethernet jumbo frame
constexpr int kMaxBufferCount = 64;            // frames in flight per camera
constexpr int kMaxKept = 1000;                 // history copies, sessions kept
constexpr int kMaxWaitMs = 60'000;             // set window/timeout, hold-off, frame timeout

fs::path resolve(const fs::path& p, const fs::path& config_file) {
  if (p.is_absolute() || p.empty()) return p;
  return config_file.parent_path() / p;
}

// acquire/ reports with its own ConfigError; re-raise at the key that carried the value.
template <typename F>
auto atKey(const TomlNode& n, F&& f) {
  try {
    return f();
  } catch (const acquire::ConfigError& e) {
    n.fail(e.what());
  }
}

int positive(const TomlNode& t, const std::string& key, int fallback, int min = 1,
             int max = 1'000'000) {
  if (!t.has(key)) return fallback;
  const std::int64_t v = t.at(key).integer();
  if (v < min || v > max)
    t.at(key).fail("must be between " + std::to_string(min) + " and " + std::to_string(max));
  return static_cast<int>(v);
}

double positiveNumber(const TomlNode& t, const std::string& key, double fallback,
                      double max = std::numeric_limits<double>::max(),
                      const std::string& unit = "") {
  if (!t.has(key)) return fallback;
  const double v = t.at(key).number();
  if (!(v > 0)) t.at(key).fail("must be > 0");
  if (v > max)
    t.at(key).fail("must be > 0 and at most " + std::to_string(static_cast<long long>(max)) +
                   (unit.empty() ? "" : " ") + unit + ", got " + spec::shortNumber(v));
  return v;
}

// An unsigned 32-bit register or id (GigE Vision action keys, uids, gids).
std::uint32_t uint32At(const TomlNode& n, std::int64_t max = 0xFFFFFFFFLL) {
  const std::int64_t v = n.integer();
  if (v < 0 || v > max) n.fail("must be between 0 and " + std::to_string(max));
  return static_cast<std::uint32_t>(v);
}

// A user or group by name or id. A name this system lacks is not thrown at once but recorded in
// `unresolved` ("FILE:LINE: key: no group named …"): checkEnvironment refuses the start with
// every one of them, so --check names them all in one run (the accounts come from the package's
// sysusers.d, and an installer fixing them one run at a time was told of the next only after).
std::optional<std::uint32_t> accountId(const TomlNode& n, bool group,
                                       std::vector<std::string>& unresolved) {
  if (n.isInteger()) return uint32At(n, 0xFFFFFFFELL);  // (id_t)-1 means "no change"
  const std::string name = n.string();
  if (group) {
    if (const ::group* g = ::getgrnam(name.c_str())) return g->gr_gid;
  } else if (const ::passwd* p = ::getpwnam(name.c_str())) {
    return p->pw_uid;
  }
  try {
    n.fail(std::string("no ") + (group ? "group" : "user") + " named '" + name +
           "' on this system (the package's sysusers.d makes spancal and spancal-read: "
           "systemd-sysusers)");
  } catch (const InputError& e) {
    unresolved.push_back(e.what());
  }
  return std::nullopt;
}

CameraEntry parseCamera(const TomlNode& c, const fs::path& file) {
  c.onlyKeys({"name", "serial", "selector", "role", "intrinsics", "pixel_format", "exposure_us",
              "gain", "packet_size", "packet_delay_ns", "packet_socket", "buffer_count", "roi"});
  CameraEntry e;
  e.name = c.at("name").string();
  if (e.name.empty() || e.name.find_first_of("/ \t") != std::string::npos)
    c.at("name").fail("a camera name must be non-empty, without '/' or spaces");
  if (c.has("serial") == c.has("selector"))
    c.fail("camera '" + e.name + "': give exactly one of 'serial' or 'selector'");
  e.selector = c.has("serial") ? "serial:" + c.at("serial").string() : c.at("selector").string();
  const std::string role = c.stringOr("role", "member");
  if (role != "base" && role != "member") c.at("role").fail("expected \"base\" or \"member\"");
  e.base = role == "base";
  e.intrinsics_file = resolve(c.at("intrinsics").string(), file);
  try {
    e.intrinsics = loadIntrinsics(e.intrinsics_file);
    e.intrinsics_covariance = loadIntrinsicsCovariance(e.intrinsics_file);
  } catch (const InputError& err) {
    c.at("intrinsics").fail(err.what());
  }
  auto& a = e.acquisition;
  a.label = e.name;
  a.selector = acquire::CameraSelector::parse(e.selector);
  if (c.has("pixel_format"))
    a.pixel_format = atKey(c.at("pixel_format"), [&] {
      return acquire::pixel_format_from_string(c.at("pixel_format").string());
    });
  // Bounds that catch a unit slip long before a camera is asked (docs/reliability.md).
  if (c.has("exposure_us"))
    a.exposure_us = positiveNumber(c, "exposure_us", 0, kMaxExposureUs, "µs (10 s)");
  if (c.has("gain")) a.gain = c.at("gain").number();
  if (c.has("packet_size"))
    a.packet_size = positive(c, "packet_size", 0, 576, kMaxPacketSize);  // the largest jumbo frame
  if (c.has("packet_delay_ns")) {
    a.packet_delay_ns = c.at("packet_delay_ns").integer();
    if (a.packet_delay_ns < 0 || a.packet_delay_ns > 1'000'000'000)
      c.at("packet_delay_ns").fail("must be between 0 and 1000000000 ns");
  }
  a.packet_socket = c.booleanOr("packet_socket", a.packet_socket);
  a.buffer_count = positive(c, "buffer_count", a.buffer_count, 2, kMaxBufferCount);
  // roi = [x, y, width, height] on the sensor; the intrinsics must be of that size, and at
  // start the camera's image size is checked against them (acquire::CameraConfig).
  if (c.has("roi")) {
    const TomlNode r = c.at("roi");
    std::vector<std::int64_t> v;
    for (std::size_t k = 0; k < r.size(); ++k) v.push_back(r.at(k).integer());
    if (v.size() != 4 || v[0] < 0 || v[1] < 0 || v[2] <= 0 || v[3] <= 0)
      r.fail("expected [x, y, width, height] with x, y >= 0 and width, height > 0");
    a.roi = acquire::Roi{static_cast<int>(v[0]), static_cast<int>(v[1]), static_cast<int>(v[2]),
                         static_cast<int>(v[3])};
    if (a.roi->width != e.intrinsics.width || a.roi->height != e.intrinsics.height)
      r.fail("camera '" + e.name + "': roi is " + std::to_string(a.roi->width) + "x" +
             std::to_string(a.roi->height) + " but its intrinsics (" +
             e.intrinsics_file.filename().string() + ") are for " +
             std::to_string(e.intrinsics.width) + "x" + std::to_string(e.intrinsics.height));
  }
  a.expected_size = acquire::CameraConfig::Size{e.intrinsics.width, e.intrinsics.height};
  a.expected_source = e.intrinsics_file.string();
  a.queue_depth = std::min(a.queue_depth, a.buffer_count - 1);
  return e;
}

acquire::TriggerConfig parseTrigger(const TomlNode& t) {
  t.onlyKeys({"mode", "line", "activation", "action_device_key", "action_group_key",
              "action_group_mask", "free_run_fps", "set_window_ms", "set_timeout_ms"});
  acquire::TriggerConfig c;
  if (t.has("mode"))
    c.mode = atKey(t.at("mode"),
                   [&] { return acquire::trigger_mode_from_string(t.at("mode").string()); });
  c.line = t.stringOr("line", c.line);
  c.activation = t.stringOr("activation", c.activation);
  if (t.has("action_device_key")) c.action_device_key = uint32At(t.at("action_device_key"));
  if (t.has("action_group_key")) c.action_group_key = uint32At(t.at("action_group_key"));
  if (t.has("action_group_mask")) c.action_group_mask = uint32At(t.at("action_group_mask"));
  c.free_run_fps = positiveNumber(t, "free_run_fps", c.free_run_fps, 1000, "frames/s");
  return c;
}

void parseGpio(const TomlNode& g, DaemonConfig& cfg) {
  g.onlyKeys({"backend", "chip", "debounce_ms", "trigger_pulse_us", "input", "output"});
  cfg.gpio_backend = g.stringOr("backend", "libgpiod");
  if (cfg.gpio_backend != "libgpiod" && cfg.gpio_backend != "pipe" && cfg.gpio_backend != "none")
    g.at("backend").fail("expected \"libgpiod\", \"pipe\" or \"none\"");
  const std::string chip = g.stringOr("chip", "gpiochip0");
  const double debounce_ms = g.numberOr("debounce_ms", 10);
  if (debounce_ms < 0 || debounce_ms > 1000) g.at("debounce_ms").fail("must be 0..1000 ms");
  cfg.gpio.trigger_pulse_width = std::chrono::microseconds(positive(g, "trigger_pulse_us", 1000));
  static const std::set<std::string> output_roles = {"trigger",   "lamp_ready", "lamp_busy",
                                                     "lamp_good", "lamp_bad",   "buzzer"};
  std::set<std::string> seen;
  // One line of one chip serves one role: two roles on a line would read one contact twice.
  std::map<std::pair<std::string, std::string>, std::string> used;
  auto lineOf = [&](const TomlNode& n, const std::string& line_chip, const std::string& role) {
    const TomlNode l = n.at("line");
    if (l.isInteger() && (l.integer() < 0 || l.integer() > 65535))
      l.fail("a GPIO line offset must be between 0 and 65535");
    const std::string line = l.isInteger() ? std::to_string(l.integer()) : l.string();
    if (line.empty()) l.fail("a GPIO line name must not be empty");
    const auto [it, fresh] = used.insert({{line_chip, line}, role});
    if (!fresh)
      l.fail("line " + line + " of " + line_chip + " is already used by role '" + it->second + "'");
    return line;
  };
  if (g.has("input")) {
    const TomlNode ins = g.at("input");
    for (std::size_t i = 0; i < ins.size(); ++i) {
      const TomlNode in = ins.at(i);
      in.onlyKeys({"role", "chip", "line", "active_low", "bias", "debounce_ms"});
      acquire::GpioInputConfig c;
      c.role = in.at("role").string();
      if (!parseInputRole(c.role))
        in.at("role").fail("unknown input role '" + c.role + "' (" + inputRoleSpellings() + ")");
      if (!seen.insert(c.role).second) in.at("role").fail("role '" + c.role + "' given twice");
      c.chip = in.stringOr("chip", chip);
      c.line = lineOf(in, c.chip, c.role);
      c.active_low = in.booleanOr("active_low", false);
      if (in.has("bias"))
        c.bias =
            atKey(in.at("bias"), [&] { return acquire::bias_from_string(in.at("bias").string()); });
      c.debounce = std::chrono::microseconds(
          static_cast<std::int64_t>(in.numberOr("debounce_ms", debounce_ms) * 1000));
      cfg.gpio.inputs.push_back(c);
    }
  }
  if (g.has("output")) {
    const TomlNode outs = g.at("output");
    for (std::size_t i = 0; i < outs.size(); ++i) {
      const TomlNode out = outs.at(i);
      out.onlyKeys({"role", "chip", "line", "active_low", "initial"});
      acquire::GpioOutputConfig c;
      c.role = out.at("role").string();
      if (!output_roles.count(c.role))
        out.at("role").fail("unknown output role '" + c.role +
                            "' (trigger, lamp_ready, lamp_busy, lamp_good, lamp_bad, buzzer)");
      if (!seen.insert(c.role).second) out.at("role").fail("role '" + c.role + "' given twice");
      c.chip = out.stringOr("chip", chip);
      c.line = lineOf(out, c.chip, c.role);
      c.active_low = out.booleanOr("active_low", false);
      c.initial = out.booleanOr("initial", false);
      cfg.gpio.outputs.push_back(c);
    }
  }
}

// The target and the rod are read as in session.json (calib/io/spec_reader.hpp); cameras are
// the [[camera]] entries.
void parseMethod(const TomlNode& m, DaemonConfig& cfg) {
  m.onlyKeys({"type", "target", "rod"});
  const spec::KnownCamera known = [&cfg](const std::string& c) { return cfg.cameraIndex(c) >= 0; };
  const MethodTraits* traits = methodByName(m.at("type").string());
  if (!traits) m.at("type").fail("expected " + methodChoices());
  cfg.method = traits->method;
  spec::visitMethod(cfg.method, [&](auto parts) {
    parts.read(m, cfg, spec::PartsFormat{false, "group"}, known);
  });
}

// The method's parts (calib/io/method_parts.hpp) say what a placement's shots are. Method R:
// each placement visits pin groups (default every group, in rod order). Method L: each
// placement is one shot of the bar where a set of cameras (a pair: the base and one other)
// sees it; `placements = N` takes the pairs in turn.
// [plan] free_views = { cam1 = 15, … } (issue 24): free views per camera, after the placements,
// each camera's in turn in [[camera]] order. Their prompts are the service's guidance (what makes
// intrinsics observable), so a count is all a camera needs.
void parseFreeViews(const TomlNode& f, DaemonConfig& cfg) {
  if (const char* no = spec::visitMethod(cfg.method, [](auto parts) { return parts.kNoFreeViews; }))
    f.fail(no);
  const std::vector<std::string> keys = f.keys();
  for (const auto& k : keys)
    if (cfg.cameraIndex(k) < 0)
      f.at(k).fail("unknown camera '" + printableBytes(k) + "' (not in [[camera]])");
  int index = 0;
  for (const auto& c : cfg.cameras) {
    if (!f.has(c.name)) continue;
    const TomlNode n = f.at(c.name);
    const std::int64_t count = n.integer();
    if (count < 0 || count > kMaxFreeViews)
      n.fail("free views of camera '" + c.name + "': " + std::to_string(count) + " is outside 0.." +
             std::to_string(kMaxFreeViews));
    if (index + count > kMaxFreeViews)
      n.fail("more than " + std::to_string(kMaxFreeViews) + " free views in all");
    for (std::int64_t k = 0; k < count; ++k) cfg.plan.push_back({"", {{"", {c.name}}}, index++});
  }
}

void parsePlacements(const TomlNode& p, DaemonConfig& cfg);

void parsePlan(const TomlNode& p, DaemonConfig& cfg) {
  parsePlacements(p, cfg);
  if (p.has("free_views")) parseFreeViews(p.at("free_views"), cfg);
}

void parsePlacements(const TomlNode& p, DaemonConfig& cfg) {
  p.onlyKeys({"placements", "prompt", "placement", "free_views"});
  if (p.has("placements") == p.has("placement"))
    p.fail("give either 'placements' (a count) or [[plan.placement]] entries");
  const std::string default_prompt = p.stringOr(
      "prompt", spec::visitMethod(cfg.method, [](auto parts) { return parts.kDefaultPrompt; }));
  const spec::KnownCamera known = [&cfg](const std::string& c) { return cfg.cameraIndex(c) >= 0; };
  std::vector<PlanShot> pairs;
  const std::string base = cfg.baseCamera().name;
  for (const auto& c : cfg.cameras)
    if (c.name != base) pairs.push_back({"", {base, c.name}});
  if (p.has("placements")) {
    const int n = positive(p, "placements", 0, 1, kMaxPlacements);
    for (int k = 0; k < n; ++k)
      cfg.plan.push_back({default_prompt, spec::visitMethod(cfg.method, [&](auto parts) {
                            return parts.defaultShots(cfg, pairs, k);
                          })});
    return;
  }
  const TomlNode list = p.at("placement");
  if (list.size() > static_cast<std::size_t>(kMaxPlacements))
    list.fail(std::to_string(list.size()) + " placements; at most " +
              std::to_string(kMaxPlacements));
  for (std::size_t i = 0; i < list.size(); ++i) {
    const TomlNode e = list.at(i);
    e.onlyKeys({"prompt", "groups", "cameras"});
    PlanPlacement pl{e.stringOr("prompt", default_prompt), {}};
    pl.shots =
        spec::visitMethod(cfg.method, [&](auto parts) { return parts.readShots(e, cfg, known); });
    cfg.plan.push_back(pl);
  }
}

void parseGates(const TomlNode& g, QualityGates& q) {
  g.onlyKeys({"max_rms_px", "max_camera_rms_px", "max_sigma_rotation_arcsec",
              "max_sigma_translation_mm", "min_views_per_camera", "min_points_per_view",
              "max_leave_one_out_arcsec", "max_leave_one_out_mm"});
  q.max_rms_px = positiveNumber(g, "max_rms_px", q.max_rms_px);
  q.max_camera_rms_px = positiveNumber(g, "max_camera_rms_px", q.max_camera_rms_px);
  q.max_sigma_rotation_arcsec =
      positiveNumber(g, "max_sigma_rotation_arcsec", q.max_sigma_rotation_arcsec);
  q.max_sigma_translation_mm =
      positiveNumber(g, "max_sigma_translation_mm", q.max_sigma_translation_mm);
  q.min_views_per_camera = positive(g, "min_views_per_camera", q.min_views_per_camera);
  q.min_points_per_view = positive(g, "min_points_per_view", q.min_points_per_view, 4);
  q.max_leave_one_out_arcsec =
      positiveNumber(g, "max_leave_one_out_arcsec", q.max_leave_one_out_arcsec);
  q.max_leave_one_out_mm = positiveNumber(g, "max_leave_one_out_mm", q.max_leave_one_out_mm);
}

void parseGuidance(const TomlNode& g, GuidanceConfig& c) {
  g.onlyKeys({"enabled", "max_obliquity_deg", "max_edge_sigma_px", "min_rotation_change_deg",
              "min_translation_change_mm", "min_image_shift_px", "coverage_grid",
              "min_attitude_spread_deg", "min_roll_spread_deg", "min_bar_turn_spread_deg",
              "warn_only"});
  auto& L = c.limits;
  c.enabled = g.booleanOr("enabled", c.enabled);
  L.max_obliquity_deg = positiveNumber(g, "max_obliquity_deg", L.max_obliquity_deg);
  if (L.max_obliquity_deg >= 90) g.at("max_obliquity_deg").fail("must be below 90");
  L.max_edge_sigma_px = positiveNumber(g, "max_edge_sigma_px", L.max_edge_sigma_px);
  L.min_rotation_change_deg =
      positiveNumber(g, "min_rotation_change_deg", L.min_rotation_change_deg);
  L.min_translation_change_mm =
      positiveNumber(g, "min_translation_change_mm", L.min_translation_change_mm);
  L.min_image_shift_px = positiveNumber(g, "min_image_shift_px", L.min_image_shift_px);
  L.grid = positive(g, "coverage_grid", L.grid);
  if (L.grid > 10) g.at("coverage_grid").fail("must be between 1 and 10");
  L.min_attitude_spread_deg =
      positiveNumber(g, "min_attitude_spread_deg", L.min_attitude_spread_deg);
  L.min_roll_spread_deg = positiveNumber(g, "min_roll_spread_deg", L.min_roll_spread_deg);
  if (L.min_roll_spread_deg > 180) g.at("min_roll_spread_deg").fail("must be at most 180");
  L.min_bar_turn_spread_deg =
      positiveNumber(g, "min_bar_turn_spread_deg", L.min_bar_turn_spread_deg);
  if (L.min_bar_turn_spread_deg > 90) g.at("min_bar_turn_spread_deg").fail("must be at most 90");
  if (g.has("warn_only")) {
    const TomlNode w = g.at("warn_only");
    for (std::size_t i = 0; i < w.size(); ++i) {
      const std::string k = w.at(i).string();
      if (k == "too_close")
        c.warn_only.push_back(guidance::FindingKind::TooClose);
      else if (k == "too_oblique")
        c.warn_only.push_back(guidance::FindingKind::TooOblique);
      else if (k == "blurred")
        c.warn_only.push_back(guidance::FindingKind::Blurred);
      else
        w.at(i).fail("'" + k + "' is not a guidance finding (too_close, too_oblique, blurred)");
    }
  }
}

unsigned parseMode(const TomlNode& n) {
  const std::string s = n.string();
  std::size_t used = 0;
  unsigned long v = 0;
  try {
    v = std::stoul(s, &used, 8);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || s.empty() || v > 0777)
    n.fail("expected an octal file mode as a string, e.g. \"0640\"");
  if (v & 0002) n.fail("world-writable output files are refused");
  if ((v & 0600) != 0600)
    n.fail("the owner (the service) must be able to read and write its files, e.g. \"0640\"");
  return static_cast<unsigned>(v);
}

// The [[camera]] entries: 2 to kMaxSessionCameras, names and devices each given once, one base.
void parseCameras(const TomlNode& cams, const fs::path& file, DaemonConfig& cfg) {
  if (cams.size() < 2) cams.fail("at least 2 [[camera]] entries are needed");
  if (cams.size() > static_cast<std::size_t>(kMaxSessionCameras))
    cams.fail("at most " + std::to_string(kMaxSessionCameras) + " cameras");
  for (std::size_t i = 0; i < cams.size(); ++i) {
    CameraEntry e = parseCamera(cams.at(i), file);
    if (cfg.cameraIndex(e.name) >= 0)
      cams.at(i).at("name").fail("camera name '" + e.name + "' given twice");
    for (const auto& other : cfg.cameras)
      if (other.selector == e.selector)
        cams.at(i).fail("cameras '" + other.name + "' and '" + e.name +
                        "' select the same device '" + e.selector + "'");
    cfg.cameras.push_back(std::move(e));
  }
  int bases = 0;
  for (const auto& c : cfg.cameras) bases += c.base ? 1 : 0;
  if (bases > 1) cams.fail("more than one camera has role = \"base\"");
}

// [control]: the socket, who may use it and its limits.
void parseControl(const TomlNode& c, DaemonConfig& cfg) {
  c.onlyKeys({"socket", "allowed_users", "allowed_groups", "max_message_bytes", "max_connections",
              "idle_timeout_s", "max_watchers"});
  cfg.control.socket = c.stringOr("socket", cfg.control.socket.string());
  if (c.has("allowed_users"))
    for (std::size_t i = 0; i < c.at("allowed_users").size(); ++i)
      if (const auto id = accountId(c.at("allowed_users").at(i), false, cfg.unresolved_accounts))
        cfg.control.allowed_uids.push_back(*id);
  if (c.has("allowed_groups"))
    for (std::size_t i = 0; i < c.at("allowed_groups").size(); ++i)
      if (const auto id = accountId(c.at("allowed_groups").at(i), true, cfg.unresolved_accounts))
        cfg.control.allowed_gids.push_back(*id);
  cfg.control.max_message_bytes = static_cast<std::size_t>(
      positive(c, "max_message_bytes", static_cast<int>(cfg.control.max_message_bytes), 256));
  cfg.control.max_connections = static_cast<std::size_t>(
      positive(c, "max_connections", static_cast<int>(cfg.control.max_connections)));
  if (cfg.control.max_connections > kMaxControlConnections)
    c.at("max_connections")
        .fail("at most " + std::to_string(kMaxControlConnections) +
              " (the unit's LimitNOFILE leaves room for that many and the cameras)");
  cfg.control.idle_timeout = std::chrono::seconds(
      positive(c, "idle_timeout_s", static_cast<int>(cfg.control.idle_timeout.count()), 1, 86400));
  // At least one slot stays for requests: watchers never hold every connection.
  const int conns = static_cast<int>(cfg.control.max_connections);
  cfg.control.max_watchers = static_cast<std::size_t>(
      positive(c, "max_watchers", std::min(static_cast<int>(cfg.control.max_watchers), conns - 1),
               0, conns - 1));
}

// [output] and [sessions]: where revisions and session records go, how many are kept.
void parseFolders(const TomlNode& root, const fs::path& file, DaemonConfig& cfg) {
  if (root.has("output")) {
    const TomlNode o = root.at("output");
    o.onlyKeys({"dir", "mode", "group", "history"});
    cfg.output.dir = resolve(o.stringOr("dir", cfg.output.dir.string()), file);
    if (o.has("mode")) cfg.output.mode = parseMode(o.at("mode"));
    if (o.has("group")) {
      cfg.output.gid = accountId(o.at("group"), true, cfg.unresolved_accounts);
      cfg.output.group_name =
          o.at("group").isInteger() ? std::to_string(*cfg.output.gid) : o.at("group").string();
    }
    cfg.output.history = positive(o, "history", cfg.output.history, 0, kMaxKept);
  }
  if (root.has("sessions")) {
    const TomlNode s = root.at("sessions");
    s.onlyKeys({"dir", "keep"});
    cfg.sessions.dir = resolve(s.stringOr("dir", cfg.sessions.dir.string()), file);
    cfg.sessions.keep = positive(s, "keep", cfg.sessions.keep, 1, kMaxKept);
  }
}

// [session]: commit without review, the confirm hold-off, the frame timeout.
void parseBehaviour(const TomlNode& s, DaemonConfig& cfg) {
  s.onlyKeys({"auto_commit", "confirm_holdoff_ms", "frame_timeout_ms"});
  cfg.behaviour.auto_commit = s.booleanOr("auto_commit", cfg.behaviour.auto_commit);
  cfg.behaviour.confirm_holdoff =
      std::chrono::milliseconds(positive(s, "confirm_holdoff_ms", 500, 0, kMaxWaitMs));
  cfg.behaviour.frame_timeout =
      std::chrono::milliseconds(positive(s, "frame_timeout_ms", 2000, 1, kMaxWaitMs));
}

// A seated-contact input names a pin group of the rod.
void requireSeatedGroupsExist(const TomlNode& root, const DaemonConfig& cfg) {
  for (const auto& in : cfg.gpio.inputs) {
    const auto role = parseInputRole(in.role);
    if (!role || role->kind != InputRole::Kind::Seated) continue;
    const std::string& g = role->group;
    if (std::none_of(cfg.rod.groups.begin(), cfg.rod.groups.end(),
                     [&](const RodGroupSpec& s) { return s.name == g; }))
      root.at("gpio").fail("input role '" + in.role + "' names no pin group '" + g + "'");
  }
}

// Every camera is in some shot of the plan, or the session could never calibrate it.
void requireEveryCameraInPlan(const TomlNode& plan, const DaemonConfig& cfg) {
  for (const auto& c : cfg.cameras) {
    bool seen = false;
    for (const auto& pl : cfg.plan)
      for (const auto& shot : pl.shots)
        if (!pl.isFreeView())  // a camera's free views do not place it in the rig
          seen = seen ||
                 std::find(shot.cameras.begin(), shot.cameras.end(), c.name) != shot.cameras.end();
    if (!seen) plan.fail("camera '" + c.name + "' is in no placement of the plan");
  }
}

// The guidance's limits that follow from the rest: a view's points as the gate counts them, and
// with intrinsics refined (a file's covariance or [tolerances] intrinsics_sigma) the method's
// call for the motion that makes them observable (method R: the turn about the rod).
void setGuidanceRules(DaemonConfig& cfg) {
  cfg.guidance.limits.min_points = cfg.gates.min_points_per_view;
  bool refined = false;
  for (const auto& c : cfg.cameras) refined = refined || c.intrinsics_covariance.has_value();
  for (double s : cfg.tolerances.intrinsics_sigma) refined = refined || s > 0;
  const MethodTraits& traits = methodTraits(cfg.method);
  if (traits.roll_about_rod_rule && refined)
    cfg.guidance.limits.roll_axis_target = cfg.rod.direction_target;
  cfg.guidance.limits.bar_turn_rule = traits.bar_turn_rule && refined;
}

}  // namespace

const CameraEntry& DaemonConfig::baseCamera() const {
  for (const auto& c : cameras)
    if (c.base) return c;
  return cameras.front();
}

int DaemonConfig::cameraIndex(const std::string& name) const {
  for (std::size_t i = 0; i < cameras.size(); ++i)
    if (cameras[i].name == name) return static_cast<int>(i);
  return -1;
}

DaemonConfig parseConfig(const std::string& text, const fs::path& file) {
  toml::table doc;
  try {
    doc = toml::parse(text, file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(file.string() + ":" + std::to_string(e.source().begin.line) + ":" +
                     std::to_string(e.source().begin.column) + ": " + std::string(e.description()));
  }
  const TomlNode root(&doc, file.string(), "");
  root.onlyKeys({"camera", "trigger", "gpio", "method", "plan", "gates", "guidance", "control",
                 "output", "sessions", "session", "check", "tolerances"});
  DaemonConfig cfg;
  cfg.file = file;

  parseCameras(root.at("camera"), file, cfg);
  if (root.has("trigger")) {
    const TomlNode t = root.at("trigger");
    cfg.trigger = parseTrigger(t);
    cfg.sets.window_ns = positive(t, "set_window_ms", 50, 1, kMaxWaitMs) * 1'000'000LL;
    cfg.sets.timeout_ns = positive(t, "set_timeout_ms", 200, 1, kMaxWaitMs) * 1'000'000LL;
    if (cfg.sets.timeout_ns < cfg.sets.window_ns)
      t.at("set_timeout_ms").fail("must be at least set_window_ms");
  }
  if (root.has("gpio"))
    parseGpio(root.at("gpio"), cfg);
  else
    cfg.gpio_backend = "none";
  if (cfg.trigger.mode == acquire::TriggerMode::Hardware &&
      std::none_of(cfg.gpio.outputs.begin(), cfg.gpio.outputs.end(),
                   [](const auto& o) { return o.role == "trigger"; }))
    root.at("trigger").at("mode").fail(
        "hardware trigger needs a [[gpio.output]] with role \"trigger\"");
  parseMethod(root.at("method"), cfg);
  cfg.gates.min_points_per_view = calibrationMethod(cfg.method).defaultMinPointsPerView();
  if (root.has("tolerances"))
    cfg.tolerances = spec::readTolerances(root.at("tolerances"), cfg.method);
  // Method R: every camera must be seen from some pin group, or it cannot be calibrated.
  std::vector<std::string> camera_names;
  for (const auto& c : cfg.cameras) camera_names.push_back(c.name);
  spec::visitMethod(cfg.method, [&](auto parts) {
    parts.requireEveryCameraSeen(root.at("method"), cfg, camera_names);
  });
  requireSeatedGroupsExist(root, cfg);
  parsePlan(root.at("plan"), cfg);
  requireEveryCameraInPlan(root.at("plan"), cfg);
  if (root.has("gates")) parseGates(root.at("gates"), cfg.gates);
  if (root.has("guidance")) parseGuidance(root.at("guidance"), cfg.guidance);
  setGuidanceRules(cfg);

  if (root.has("control")) parseControl(root.at("control"), cfg);
  parseFolders(root, file, cfg);
  if (root.has("session")) parseBehaviour(root.at("session"), cfg);
  if (root.has("check")) parseCheckSection(root.at("check"), cfg);
  checkConfigPaths(root, cfg);
  checkAgainstTargetAndPlan(root, cfg);
  return cfg;
}

DaemonConfig loadConfig(const fs::path& file) {
  return parseConfig(readInputFile(file, kMaxTextFileBytes, "configuration file"), file);
}

}  // namespace spancal::daemon
