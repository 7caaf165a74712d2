#pragma once
// spancald's configuration (TOML; commented example: docs/examples/spancald.toml). Loading
// checks everything before the service starts: an unknown key, a wrong type, a camera that
// the plan or the rod names but that is not configured, an unreadable intrinsics file — each
// is an InputError naming the file, the line and the key. The service never starts
// half-configured.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "acquire/camera.hpp"
#include "acquire/frame_set.hpp"
#include "acquire/gpio_backend.hpp"
#include "calib/core/camera.hpp"
#include "calib/io/session.hpp"
#include "calib/target/circle_grid_target.hpp"
#include "daemon/common/session_plan.hpp"

namespace spancal::daemon {

struct CameraEntry {
  std::string name;                       // as in sessions and extrinsics files
  std::string selector;                   // "serial:…", "name:…", "ip:…", "id:…"
  bool base = false;                      // role = "base": the frame of the extrinsics
  std::filesystem::path intrinsics_file;  // absolute (resolved against the config's folder)
  CameraIntrinsics intrinsics;
  // The file's intrinsics_covariance / intrinsics_sigma, if it has one: recorded with the
  // session's copy of the file, so the solve refines these intrinsics with it as their prior.
  std::optional<IntrinsicsCovariance> intrinsics_covariance;
  acquire::CameraConfig acquisition;  // selector, pixel format, exposure, packets
};

inline constexpr std::size_t kMaxControlConnections = 1024;

struct ControlConfig {
  std::filesystem::path socket = "/run/spancald/control.sock";
  std::vector<std::uint32_t> allowed_uids;  // besides the service's own uid
  std::vector<std::uint32_t> allowed_gids;  // a peer whose primary gid is listed is allowed
  std::size_t max_message_bytes = 64 * 1024;
  // Connections open at once (each costs a descriptor; the unit's LimitNOFILE is far above).
  std::size_t max_connections = 64;
  // A connection that completes no request line this long is closed (a watcher is not): a
  // byte now and then without a newline does not keep it open.
  std::chrono::seconds idle_timeout{300};
  // Connections that may "watch" at once; the server also keeps at least one slot for requests
  // (min(max_watchers, max_connections - 1)), so watchers can never take every slot.
  std::size_t max_watchers = 16;
  // The uid counted as the service's own; unset: geteuid(). Not in the file: a seam for tests
  // that run as one user and need a peer the rule refuses.
  std::optional<std::uint32_t> service_uid;
};

struct OutputConfig {
  std::filesystem::path dir = "/var/lib/spancald/extrinsics";
  unsigned mode = 0640;
  std::optional<std::uint32_t> gid;  // group given to the files (measurement software's)
  std::string group_name;            // as written in the file, for messages
  int history = 20;                  // previous versions kept
};

struct SessionStorage {
  std::filesystem::path dir = "/var/lib/spancald/sessions";
  int keep = 20;  // most recent sessions kept; older ones removed after each session
};

// [check]: the check session (docs/check.md): the first `placements` placements of the plan
// (method L: of each camera pair the plan places the bar for), tested against the committed
// extrinsics at the false-alarm rate `false_alarm` (the chance that a check of an unmoved rig
// says "moved" or "does not fit"), cameras with fewer than `min_points` circles (method R) or
// `min_bar_points` bar points (method L) "cannot tell".
struct CheckConfig {
  double false_alarm = 0.001;  // measured: docs/check.md "Thresholds"
  int min_points = 12;
  int min_bar_points = 6;
  int placements = 1;
};

struct DaemonConfig {
  std::filesystem::path file;  // where it was read from
  std::vector<CameraEntry> cameras;
  acquire::TriggerConfig trigger;
  // [trigger] set_window_ms / set_timeout_ms: how long after a trigger a frame still belongs to
  // its set, and when an incomplete set is closed (a slow or shared link needs more).
  acquire::FrameSetConfig sets;
  acquire::GpioConfig gpio;
  std::string gpio_backend = "none";  // "libgpiod", "pipe" (tests, demo), "none"
  Method method = Method::R;
  CircleGridTargetConfig grid;  // method R
  RodSpec rod;                  // method R
  BarTargetConfig bar;          // method L
  std::vector<PlanPlacement> plan;
  QualityGates gates;
  GuidanceConfig guidance;
  ControlConfig control;
  OutputConfig output;
  SessionStorage sessions;
  SessionBehaviour behaviour;
  CheckConfig check;
  // [tolerances]: session.json's "tolerances" (same reader, keys and meaning,
  // docs/session-format.md), written into every recorded session and so used by its solve.
  // Absent: every input exact, as in session.json.
  SessionTolerances tolerances;
  // Users and groups named in [control] and [output] that this system lacks, each as
  // "FILE:LINE: key: no group named …": checkEnvironment refuses the start with all of them.
  std::vector<std::string> unresolved_accounts;

  const CameraEntry& baseCamera() const;
  int cameraIndex(const std::string& name) const;  // -1 if absent
};

// The check session's plan: the first check.placements placements of the plan (method L: of
// each set of cameras its placements are for).
std::vector<PlanPlacement> checkPlan(const DaemonConfig& config);

// Throws InputError "FILE:LINE: key.path: what is wrong".
DaemonConfig parseConfig(const std::string& text, const std::filesystem::path& file);
DaemonConfig loadConfig(const std::filesystem::path& file);

}  // namespace spancal::daemon
