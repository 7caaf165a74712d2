#include "daemon/common/config_checks.hpp"

#include <sys/un.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "calib/io/spec_reader.hpp"
#include "daemon/common/socket_path.hpp"

namespace spancal::daemon {

namespace fs = std::filesystem;

namespace {

fs::path normal(const fs::path& p) {
  std::error_code ec;
  const fs::path abs = fs::absolute(p, ec);
  const fs::path c = fs::weakly_canonical(ec ? p : abs, ec);
  fs::path n = (ec ? abs : c).lexically_normal();
  if (n.filename().empty() && n.has_parent_path() && n != n.root_path()) n = n.parent_path();
  return n;  // "/a/b/" and "/a/b" compare equal
}

// True when `child` is `parent` or below it (both normalised, absolute).
bool within(const fs::path& child, const fs::path& parent) {
  auto c = child.begin();
  for (auto p = parent.begin(); p != parent.end(); ++p, ++c) {
    if (p->empty()) continue;  // trailing separator
    if (c == child.end() || *p != *c) return false;
  }
  return true;
}

// The node to blame for a key of `table` that may have been left at its default.
TomlNode keyNode(const TomlNode& root, const char* table, const char* key) {
  if (root.has(table)) {
    const TomlNode t = root.at(table);
    return t.has(key) ? t.at(key) : t;
  }
  return root;
}

}  // namespace

void checkConfigPaths(const TomlNode& root, const DaemonConfig& cfg) {
  const fs::path out = normal(cfg.output.dir), sessions = normal(cfg.sessions.dir);
  for (const char* pseudo : {"/proc", "/sys", "/dev"}) {
    if (within(out, pseudo))
      keyNode(root, "output", "dir")
          .fail(out.string() + " is under " + pseudo + ", not a place for files");
    if (within(sessions, pseudo))
      keyNode(root, "sessions", "dir")
          .fail(sessions.string() + " is under " + pseudo + ", not a place for files");
  }
  if (within(out, sessions))
    keyNode(root, root.has("sessions") ? "sessions" : "output", "dir")
        .fail("sessions.dir (" + sessions.string() + ") " + (out == sessions ? "is" : "contains") +
              " output.dir (" + out.string() +
              "): pruning old sessions could delete the committed extrinsics; use separate "
              "folders, e.g. /var/lib/spancald/sessions and /var/lib/spancald/extrinsics");
  if (within(sessions, out))
    keyNode(root, root.has("sessions") ? "sessions" : "output", "dir")
        .fail("sessions.dir (" + sessions.string() + ") is inside output.dir (" + out.string() +
              "): use separate folders");
  const std::size_t max_socket = sizeof(sockaddr_un{}.sun_path) - 1;
  const TomlNode socket_key = keyNode(root, "control", "socket");
  if (cfg.control.socket.empty()) socket_key.fail("must not be empty");
  if (cfg.control.socket.string().size() > max_socket)
    socket_key.fail("path is " + std::to_string(cfg.control.socket.string().size()) +
                    " bytes; a Unix socket path holds at most " + std::to_string(max_socket));
  const fs::path socket = normal(cfg.control.socket);
  for (const char* pseudo : {"/proc", "/sys"})
    if (within(socket, pseudo))
      socket_key.fail(socket.string() + " is under " + pseudo +
                      ", not a place for a socket; use e.g. /run/spancald/control.sock");
  for (const auto& [folder, key] : {std::pair{out, "output.dir"}, {sessions, "sessions.dir"}})
    if (within(socket, folder))
      socket_key.fail(socket.string() + " is inside " + key + " (" + folder.string() +
                      "): the socket must not share a folder with the files the service keeps; "
                      "use e.g. /run/spancald/control.sock");
}

void checkAgainstTargetAndPlan(const TomlNode& root, const DaemonConfig& cfg) {
  // The most points one view of each camera can hold.
  std::vector<std::pair<std::string, int>> most;  // camera, points; with why in `source`
  std::string source;
  if (cfg.method == Method::R) {
    const int n = cfg.grid.cols * cfg.grid.rows;
    for (const auto& c : cfg.cameras) most.push_back({c.name, n});
    source = "the " + std::to_string(cfg.grid.cols) + "x" + std::to_string(cfg.grid.rows) +
             " grid has " + std::to_string(n) + " circles";
  } else {
    for (const auto& c : cfg.cameras) {
      const auto r = cfg.bar.camera_ranges.find(c.name);
      most.push_back(
          {c.name, r == cfg.bar.camera_ranges.end() ? cfg.bar.num_points : r->second.size()});
    }
  }
  auto limitFor = [&](const char* table, const char* key, int value, int min) {
    for (const auto& [camera, n] : most) {
      if (value <= n) continue;
      const std::string why = cfg.method == Method::R
                                  ? source
                                  : "camera " + camera + " sees at most " + std::to_string(n) +
                                        " of the bar's " + std::to_string(cfg.bar.num_points) +
                                        " points (method.target.camera_ranges)";
      keyNode(root, table, key)
          .fail(std::string(table) + "." + key + " = " + std::to_string(value) +
                " can never be met: " + why + "; accepted: " + std::to_string(min) + ".." +
                std::to_string(n));
    }
  };
  limitFor("gates", "min_points_per_view", cfg.gates.min_points_per_view, 4);
  if (cfg.method == Method::R)
    limitFor("check", "min_points", cfg.check.min_points, 1);
  else
    limitFor("check", "min_bar_points", cfg.check.min_bar_points, 3);

  for (std::size_t i = 0; i < cfg.rod.groups.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (std::abs(cfg.rod.groups[i].offset_mm - cfg.rod.groups[j].offset_mm) < 1e-3)
        root.at("method")
            .at("rod")
            .at("group")
            .at(i)
            .at("offset_mm")
            .fail("groups '" + cfg.rod.groups[j].name + "' and '" + cfg.rod.groups[i].name +
                  "' are both at " + spec::shortNumber(cfg.rod.groups[i].offset_mm) +
                  " mm: each pin group needs an offset of its own along the rod");

  if (root.has("gates") && root.at("gates").has("min_views_per_camera")) {
    for (const auto& c : cfg.cameras) {
      int views = 0;
      for (const auto& pl : cfg.plan)
        for (const auto& shot : pl.shots)
          views += std::count(shot.cameras.begin(), shot.cameras.end(), c.name) > 0 ? 1 : 0;
      if (cfg.gates.min_views_per_camera > views)
        root.at("gates")
            .at("min_views_per_camera")
            .fail(std::to_string(cfg.gates.min_views_per_camera) +
                  " can never be met: the plan gives camera " + c.name + " " +
                  std::to_string(views) + " view(s); accepted: 1.." + std::to_string(views) +
                  " (or more placements in [plan])");
    }
  }
}

std::vector<std::string> checkEnvironment(const DaemonConfig& cfg) {
  std::vector<std::string> problems = cfg.unresolved_accounts;
  fs::path folder = cfg.control.socket.parent_path();
  if (folder.empty()) folder = ".";
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    problems.push_back(cfg.file.string() + ": control.socket: folder " + folder.string() +
                       " does not exist (systemd-tmpfiles --create makes /run/spancald)");
  if (const auto kind = nonSocketAt(cfg.control.socket.string()))
    problems.push_back(cfg.file.string() + ": control.socket: " + cfg.control.socket.string() +
                       " is " + *kind +
                       ", not a socket: the start would refuse it (spancald replaces only a stale "
                       "socket); move it away or choose another path");
  return problems;
}

std::vector<InputUncertaintyNote> describeInputUncertainty(const DaemonConfig& cfg) {
  const SessionTolerances& t = cfg.tolerances;
  std::vector<InputUncertaintyNote> notes;
  auto num = [](double v) { return spec::shortNumber(v); };
  std::string stated;
  for (std::size_t i = 0; i < t.intrinsics_sigma.size(); ++i)
    if (t.intrinsics_sigma[i] > 0)
      stated += std::string(stated.empty() ? "" : " ") + spec::kIntrinsicsSigmaKeys[i] + " " +
                num(t.intrinsics_sigma[i]);
  for (const auto& c : cfg.cameras) {
    if (c.intrinsics_covariance)
      notes.push_back({false, "camera " + c.name + ": intrinsics refined, 1σ from " +
                                  c.intrinsics_file.filename().string() + "'s covariance"});
    else if (!stated.empty())
      notes.push_back({false, "camera " + c.name + ": intrinsics refined, 1σ from [tolerances] " +
                                  "intrinsics_sigma (" + stated + ")"});
    else
      notes.push_back({true, "camera " + c.name + ": intrinsics taken as exact (" +
                                 c.intrinsics_file.filename().string() +
                                 " has no covariance, [tolerances] no intrinsics_sigma): the "
                                 "calibration's 1σ leaves out their error"});
  }
  auto scale = [&](const char* what, double sigma, const char* key) {
    if (sigma > 0)
      notes.push_back(
          {false, std::string(what) + ": 1σ " + num(sigma) + " ([tolerances] " + key + ")"});
    else
      notes.push_back({true, std::string(what) + ": taken as exact (no [tolerances] " + key + ")"});
  };
  for (const ScaleTolerance& s : methodTraits(cfg.method).scale_tolerances)
    scale(s.label, toleranceValue(t, s.key), s.key);
  if (t.temperature_difference_k != 0 || t.temperature_sigma_k > 0)
    notes.push_back({false, "temperature: " + num(t.temperature_difference_k) + " K from the " +
                                "reference, 1σ " + num(t.temperature_sigma_k) + " K"});
  return notes;
}

}  // namespace spancal::daemon
