#include "daemon/spancald/config_checks.hpp"

#include <sys/un.h>

#include <filesystem>

#include "calib/io/spec_reader.hpp"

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
  if (cfg.control.socket.empty()) keyNode(root, "control", "socket").fail("must not be empty");
  if (cfg.control.socket.string().size() > max_socket)
    keyNode(root, "control", "socket")
        .fail("path is " + std::to_string(cfg.control.socket.string().size()) +
              " bytes; a Unix socket path holds at most " + std::to_string(max_socket));
}

std::vector<std::string> checkEnvironment(const DaemonConfig& cfg) {
  std::vector<std::string> problems;
  fs::path folder = cfg.control.socket.parent_path();
  if (folder.empty()) folder = ".";
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    problems.push_back(cfg.file.string() + ": control.socket: folder " + folder.string() +
                       " does not exist (systemd-tmpfiles --create makes /run/spancald)");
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
