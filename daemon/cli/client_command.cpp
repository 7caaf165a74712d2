// Client of spancald's control socket (docs/daemon.md): one JSON line per request, one per
// answer; `watch` follows the session's events until it ends.
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>

#include "calib/core/error.hpp"
#include "daemon/cli/commands.hpp"

namespace spancal::cli {

namespace {

constexpr const char* kDefaultSocket = "/run/spancald/control.sock";
// The service answers a request within 5 s or says it did not: waiting longer means it is
// stuck or overloaded, and the operator should be told rather than left waiting.
constexpr int kAnswerTimeoutMs = 10'000;

// A connected AF_UNIX stream socket; closed on every path out.
class ControlConnection {
 public:
  explicit ControlConnection(const std::string& path) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw InputError(std::string("socket: ") + std::strerror(errno));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.size() >= sizeof addr.sun_path) throw InputError(path + ": socket path too long");
    std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
    // A connect to a listener whose backlog is full blocks; bound it (and every write).
    const timeval tv{kAnswerTimeoutMs / 1000, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      const int e = errno;
      ::close(fd_);
      throw InputError(path + ": cannot connect to spancald (" + std::strerror(e) +
                       "); is the service running, and are you in its group?");
    }
  }
  ControlConnection(const ControlConnection&) = delete;
  ControlConnection& operator=(const ControlConnection&) = delete;
  ~ControlConnection() { ::close(fd_); }

  void send(const nlohmann::json& request) {
    const std::string line = request.dump() + "\n";
    size_t done = 0;
    while (done < line.size()) {
      const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0)
        throw InputError(std::string("control socket: write failed: ") + std::strerror(errno));
      done += static_cast<size_t>(n);
    }
  }

  // True when a line (or the end of the connection) is ready within timeout_ms (-1: ever).
  bool poll(int timeout_ms) {
    if (buffer_.find('\n') != std::string::npos) return true;
    pollfd p{fd_, POLLIN, 0};
    int ready = 0;
    do ready = ::poll(&p, 1, timeout_ms);
    while (ready < 0 && errno == EINTR);
    return ready != 0;
  }

  // Next answer or event line; throws when the service closes the connection or sends
  // nothing for timeout_ms (-1: wait for ever, for events).
  nlohmann::json receive(int timeout_ms = kAnswerTimeoutMs) {
    for (;;) {
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        const std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        try {
          return nlohmann::json::parse(line);
        } catch (const nlohmann::json::exception&) {
          throw InputError("control socket: the service sent a line that is not JSON: " + line);
        }
      }
      pollfd p{fd_, POLLIN, 0};
      const int ready = ::poll(&p, 1, timeout_ms);
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0)
        throw InputError("control socket: no answer from spancald within " +
                         std::to_string(timeout_ms / 1000) + " s; is it overloaded or stuck?");
      char chunk[4096];
      const ssize_t n = ::read(fd_, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw InputError("control socket: the service closed the connection");
      buffer_.append(chunk, static_cast<size_t>(n));
    }
  }

 private:
  int fd_ = -1;
  std::string buffer_;
};

std::string joined(const nlohmann::json& a, const char* sep) {
  std::string out;
  if (!a.is_array()) return out;
  for (const auto& x : a)
    if (x.is_string()) out += (out.empty() ? "" : sep) + x.get<std::string>();
  return out;
}

// The guidance of the service's status or shot event: the last shot's verdict with its
// reasons, then what the accepted shots still miss (docs/daemon.md "Guidance").
void printGuidance(const nlohmann::json& g) {
  if (!g.is_object()) return;
  if (g.contains("last") && g["last"].is_object()) {
    const auto& l = g["last"];
    std::printf("last placement %s shot %s: %s",
                l.value("placement", nlohmann::json()).dump().c_str(),
                l.value("shot", nlohmann::json()).dump().c_str(),
                l.value("accepted", false) ? "good" : "rejected");
    if (!l.value("accepted", false)) std::printf(": %s", joined(l["reasons"], "; ").c_str());
    std::printf("\n");
    if (l.contains("warnings") && !l["warnings"].empty())
      std::printf("warning: %s\n", joined(l["warnings"], "; ").c_str());
  }
  if (g.contains("coverage_hints") && g["coverage_hints"].is_array()) {
    if (g["coverage_hints"].empty()) {
      if (g.value("coverage_complete", false)) std::printf("coverage: complete\n");
    } else
      for (const auto& h : g["coverage_hints"])
        if (h.is_string()) std::printf("coverage: %s\n", h.get<std::string>().c_str());
  }
}

std::string str(const nlohmann::json& j, const char* k) {
  return j.is_object() && j.contains(k) && j[k].is_string() ? j[k].get<std::string>()
                                                            : std::string();
}

// Points found per camera, or why not: "cam1 48 points, cam2 not seen (no grid found)".
std::string viewsLine(const nlohmann::json& views) {
  std::string out;
  if (!views.is_array()) return out;
  for (const auto& v : views) {
    out += out.empty() ? "" : ", ";
    out += str(v, "camera") + " ";
    if (v.value("found", false))
      out += std::to_string(v.value("points", 0)) + " points";
    else
      out += "not seen" + (str(v, "reason").empty() ? "" : " (" + str(v, "reason") + ")");
  }
  return out;
}

// Each camera's 1σ as the service sends it (cameraSigma: the one 1σ the gates judge,
// docs/conventions.md), translation first as everywhere.
void printSigma(const nlohmann::json& cameras) {
  if (!cameras.is_array()) return;
  for (const auto& c : cameras)
    if (c.is_object() && c.contains("sigma_translation_mm") &&
        c["sigma_translation_mm"].is_number() && c.contains("sigma_rotation_arcsec") &&
        c["sigma_rotation_arcsec"].is_number())
      std::printf(
          "  %s 1σ %.4f mm / %.2f″%s\n", str(c, "name").c_str(),
          c["sigma_translation_mm"].get<double>(), c["sigma_rotation_arcsec"].get<double>(),
          str(c, "intrinsics").empty() ? "" : (", intrinsics " + str(c, "intrinsics")).c_str());
}

// One revision of `history` as its result record says (the service's historyJson).
void printRevision(const nlohmann::json& r) {
  std::printf("revision %s  committed %s  session %s  method %s",
              r.value("revision", nlohmann::json()).dump().c_str(), str(r, "created").c_str(),
              str(r, "session_id").c_str(), str(r, "method").c_str());
  if (!str(r, "solved").empty()) std::printf("  solved %s", str(r, "solved").c_str());
  std::printf("\n");
  if (!str(r, "error").empty()) {
    std::printf("  DOES NOT VERIFY: %s\n", str(r, "error").c_str());
    return;
  }
  if (!str(r, "note").empty()) std::printf("  %s\n", str(r, "note").c_str());
  if (!r.contains("cameras") || !r["cameras"].is_array()) return;
  for (const auto& c : r["cameras"])
    if (c.value("base", false))
      std::printf("  %s base camera, intrinsics %s\n", str(c, "name").c_str(),
                  str(c, "intrinsics").c_str());
  printSigma(r["cameras"]);
}

void printCommitted(const nlohmann::json& c) {
  if (c.is_object() && c.contains("revision")) {
    std::printf("committed: revision %s of session %s, %s (method %s)\n",
                c["revision"].dump().c_str(), str(c, "session_id").c_str(),
                str(c, "created").c_str(), str(c, "method").c_str());
    if (c.contains("cameras")) printSigma(c["cameras"]);
    if (!str(c, "cameras_error").empty())
      std::printf("  no 1σ: %s\n", str(c, "cameras_error").c_str());
  } else if (c.is_object() && c.contains("error"))
    std::printf("committed: unreadable: %s\n", str(c, "error").c_str());
  else
    std::printf("committed: nothing yet\n");
}

void printStatus(const nlohmann::json& status) {
  if (!status.is_object()) return;
  const std::string phase = str(status, "phase");
  std::printf("phase: %s", phase.c_str());
  if (!str(status, "session_id").empty() && phase != "idle")
    std::printf("  session %s", str(status, "session_id").c_str());
  if (status.value("free_view", 0) > 0 && phase != "idle") {  // issue 24: a free view's step
    std::printf("  free view %s of %s", status["free_view"].dump().c_str(),
                status.value("free_views", nlohmann::json(0)).dump().c_str());
  } else if (status.contains("placement") && status.contains("placements") && phase != "idle") {
    std::printf("  placement %s of %s", status["placement"].dump().c_str(),
                status["placements"].dump().c_str());
    if (status.contains("shot") && status.contains("shots") && status["shots"].is_number() &&
        status["shots"].get<int>() > 1)
      std::printf(", shot %s of %s", status["shot"].dump().c_str(), status["shots"].dump().c_str());
  }
  // The plan's instruction only while a shot is to be taken; after the last one it is stale.
  const bool shooting = phase == "waiting-confirm" || phase == "capturing";
  if (phase == "awaiting-commit") {
    std::printf("\nnext: review the report, then `spancal commit` (or `spancal abort`)");
  } else if (!str(status, "prompt").empty() && shooting) {
    std::printf("\nnext: %s", str(status, "prompt").c_str());
    if (!str(status, "group").empty()) std::printf(" (group %s)", str(status, "group").c_str());
    if (status.contains("expected_cameras") && !status["expected_cameras"].empty())
      std::printf(", seen by %s", joined(status["expected_cameras"], ", ").c_str());
  }
  std::printf("\n");
  if (!str(status, "message").empty()) std::printf("message: %s\n", str(status, "message").c_str());
  if (!str(status, "lamp").empty())  // what the panel shows; "not wired": no such output
    std::printf("lamp: %s%s\n", str(status, "lamp").c_str(),
                status.value("lamp_wired", true) || str(status, "lamp") == "off"
                    ? ""
                    : (" (no lamp_" + str(status, "lamp") + " output wired)").c_str());
  if (status.contains("accepted_views") && status["accepted_views"].is_object() &&
      !status["accepted_views"].empty() && phase != "idle") {
    std::string acc;
    for (const auto& [cam, n] : status["accepted_views"].items())
      acc += (acc.empty() ? "" : ", ") + cam + " " + n.dump();
    std::printf("accepted views: %s\n", acc.c_str());
  }
  if (status.contains("last_views") && !status["last_views"].empty() && phase != "idle")
    std::printf("last shot: %s\n", viewsLine(status["last_views"]).c_str());
  if (status.contains("guidance") && phase != "idle") printGuidance(status["guidance"]);
  if (status.contains("gates") && status["gates"].is_object() &&
      !status["gates"].value("pass", true))
    std::printf("gates failed: %s\n", joined(status["gates"]["failures"], "; ").c_str());
  if (status.contains("unavailable_cameras") && status["unavailable_cameras"].is_object()) {
    for (const auto& [cam, why] : status["unavailable_cameras"].items())
      std::printf("camera %s UNAVAILABLE: %s\n", cam.c_str(),
                  why.is_string() ? why.get<std::string>().c_str() : why.dump().c_str());
  }
  if (status.contains("solved") && status["solved"].is_object()) {
    const auto& sv = status["solved"];
    std::printf("solved: session %s\n", str(sv, "session_id").c_str());
    if (sv.contains("cameras")) printSigma(sv["cameras"]);
    if (sv.contains("report") && sv["report"].is_object()) {
      const auto& r = sv["report"];
      std::printf("report: %s (%s%s%s)\n", str(r, "path").c_str(), str(r, "state").c_str(),
                  str(r, "error").empty() ? "" : ": ", str(r, "error").c_str());
    }
  }
  if (status.contains("committed")) printCommitted(status["committed"]);
  if (status.contains("last_check") && status["last_check"].is_object()) {
    const auto& c = status["last_check"];
    const std::string revision =
        c.contains("committed_revision") && c["committed_revision"].is_number()
            ? ", revision " + c["committed_revision"].dump()
            : "";
    std::printf("last check: %s (session %s%s%s): %s\n", str(c, "verdict").c_str(),
                str(c, "session_id").c_str(), revision.c_str(),
                c.value("before_restart", false) ? ", before the service restarted" : "",
                str(c, "summary").c_str());
    if (c.contains("stale") && c["stale"].is_boolean() && c["stale"].get<bool>())
      std::printf("last check is STALE: %s\n", str(c, "stale_reason").c_str());
    if (c.contains("cameras") && c["cameras"].is_array())
      for (const auto& cam : c["cameras"]) std::printf("  %s\n", str(cam, "message").c_str());
  }
}

// One event of `watch`, one line: the service's words (each instruction comes once, in its
// own "say" event), the capture, the shot's points per camera with the hints a later shot can
// still follow, the end with its outcome. The lamp the panel shows ends the line.
void printEvent(const nlohmann::json& event) {
  const std::string kind = str(event, "event");
  const std::string lamp = str(event, "lamp").empty() ? "" : " [lamp " + str(event, "lamp") + "]";
  if (kind == "say") {
    std::printf("%s%s\n", str(event, "level") == "warn" ? "WARNING: " : "",
                str(event, "text").c_str());
  } else if (kind == "capture") {
    std::printf("capturing placement %s shot %s%s%s\n",
                event.value("placement", nlohmann::json()).dump().c_str(),
                event.value("shot", nlohmann::json()).dump().c_str(),
                str(event, "group").empty() ? "" : (" (group " + str(event, "group") + ")").c_str(),
                lamp.c_str());
  } else if (kind == "shot") {
    // The verdict and the next instruction were said already; this line adds what was seen.
    std::string line = std::string("  ") + (event.value("accepted", false) ? "seen" : "REJECTED") +
                       ": " + viewsLine(event.value("views", nlohmann::json::array()));
    const auto& g = event.value("guidance", nlohmann::json::object());
    const std::string hints = joined(g.value("coverage_hints", nlohmann::json::array()), "; ");
    if (!hints.empty()) line += "; hint: " + hints;
    std::printf("%s%s\n", line.c_str(), lamp.c_str());
  } else if (kind == "ended") {
    std::string line = "session " + str(event, "session_id") + " ended: " + str(event, "outcome");
    if (event.contains("committed_revision") && str(event, "outcome") == "committed")
      line += " (revision " + event["committed_revision"].dump() + ")";
    if (event.contains("gates") && event["gates"].is_object() &&
        !event["gates"].value("pass", true))
      line += "; gates failed: " + joined(event["gates"]["failures"], "; ");
    if (event.contains("check") && event["check"].is_object() &&
        event["check"].contains("cameras") && event["check"]["cameras"].is_array())
      for (const auto& cam : event["check"]["cameras"]) line += "; " + str(cam, "message");
    std::printf("%s%s\n", line.c_str(), lamp.c_str());
  } else {
    std::printf("%s\n", event.dump().c_str());  // an event this client does not know yet
  }
}

// While no event comes for a while, one line of the service's state (asked on a connection of
// its own): the operator sees that the service and the watch are alive, and what they wait for.
void printHeartbeat(const std::string& socket, int quiet_s) {
  std::string line;
  try {
    ControlConnection c(socket);
    c.send({{"cmd", "status"}});
    const nlohmann::json a = c.receive();
    const nlohmann::json st = a.value("status", nlohmann::json::object());
    const std::string phase = str(st, "phase");
    line = phase == "idle" ? "idle, waiting for a start" : phase;
    if (phase == "waiting-confirm")
      line += ", placement " + st.value("placement", nlohmann::json()).dump() + " of " +
              st.value("placements", nlohmann::json()).dump() +
              (str(st, "group").empty() ? "" : ", group " + str(st, "group"));
    if (!str(st, "lamp").empty()) line += " [lamp " + str(st, "lamp") + "]";
  } catch (const std::exception& e) {
    line = std::string("status unavailable: ") + e.what();
  }
  std::printf("... %s (no event for %d s)\n", line.c_str(), quiet_s);
}

}  // namespace

std::vector<std::pair<CLI::App*, Runner>> addClientCommands(CLI::App& app) {
  std::vector<std::pair<CLI::App*, Runner>> out;
  auto socket = std::make_shared<std::string>(kDefaultSocket);
  auto format = std::make_shared<std::string>("yaml");
  const char* simple[][2] = {
      {"status", "Show the service's state"},
      {"start", "Start a calibration session"},
      {"check", "Start a check session: has the rig moved? Nothing is committed (docs/check.md)"},
      {"confirm", "Confirm the current placement (as the foot switch does)"},
      {"abort", "Abort the session; the committed extrinsics stay"},
      {"retry", "Redo the last placement"},
      {"commit", "Commit a solved session that passed its gates (auto_commit = false)"},
      {"history", "List the committed revisions"},
      {"export", "Print the committed extrinsics (--format yaml|json|kalibr)"},
      {"watch",
       "Follow the session's events until it ends; --commits: one line per committed revision"}};
  auto as_json = std::make_shared<bool>(false);
  auto commits = std::make_shared<bool>(false);
  auto out_dir = std::make_shared<std::string>("/var/lib/spancald/extrinsics");
  auto count = std::make_shared<int>(0);
  auto heartbeat_s = std::make_shared<int>(30);
  for (const auto& [name, help] : simple) {
    auto* cmd = app.add_subcommand(name, help);
    cmd->add_option("--socket", *socket, "spancald's control socket")->capture_default_str();
    cmd->add_flag("--json", *as_json, "print the service's JSON lines as they come (scripts)");
    const std::string verb = name;
    if (verb == "export")
      cmd->add_option("--format", *format, "yaml, json or kalibr")
          ->capture_default_str()
          ->check(CLI::IsMember({"yaml", "json", "kalibr"}));
    if (verb == "watch") {
      cmd->add_flag("--commits", *commits,
                    "follow the extrinsics folder instead of the session: the current revision, "
                    "then one line per commit (needs only read access: group spancal-read)");
      cmd->add_option("--dir", *out_dir, "with --commits: spancald's [output] dir")
          ->capture_default_str();
      cmd->add_option("--count", *count, "with --commits: stop after this many lines (0: never)")
          ->check(CLI::NonNegativeNumber);
      cmd->add_option("--heartbeat", *heartbeat_s,
                      "a line of the service's state after this many seconds without an event "
                      "(0: none)")
          ->capture_default_str()
          ->check(CLI::NonNegativeNumber);
    }
    out.emplace_back(cmd, [socket, format, verb, as_json, commits, out_dir, count, heartbeat_s]() {
      if (verb == "watch" && *commits) return watchCommits(*out_dir, *count, *as_json);
      ControlConnection c(*socket);
      nlohmann::json request{{"cmd", verb}};
      if (verb == "export") request["format"] = *format;
      c.send(request);
      nlohmann::json answer = c.receive();
      const bool ok = answer.value("ok", false);
      if (*as_json) std::printf("%s\n", answer.dump().c_str());
      if (!ok) {
        std::fprintf(
            stderr, "spancal: %s refused: %s\n", verb.c_str(),
            answer.value("error", answer.value("message", std::string("no reason given"))).c_str());
        if (answer.contains("status") && !*as_json) {
          // The service's state, without its last message: that is an earlier event's, and
          // the reason of this refusal is the line above.
          nlohmann::json st = answer["status"];
          st.erase("message");
          printStatus(st);
        }
        return 1;
      }
      if (verb == "watch") {
        std::fflush(stdout);
        int quiet_s = 0;
        for (;;) {  // until the session ends or the service closes the connection
          nlohmann::json event;
          if (!c.poll(*heartbeat_s > 0 ? *heartbeat_s * 1000 : -1)) {
            quiet_s += *heartbeat_s;
            if (!*as_json) printHeartbeat(*socket, quiet_s);
            std::fflush(stdout);
            continue;
          }
          quiet_s = 0;
          event = c.receive(-1);
          if (*as_json)
            std::printf("%s\n", event.dump().c_str());
          else
            printEvent(event);
          std::fflush(stdout);
          if (str(event, "event") == "ended") break;
        }
        return 0;
      }
      if (*as_json) return 0;
      if (verb == "export") {
        std::fputs(answer.value("content", std::string()).c_str(), stdout);
        // Not in the content (a script's file stays the revision's bytes): on stderr.
        if (!str(answer, "note").empty())
          std::fprintf(stderr, "spancal export: %s\n", str(answer, "note").c_str());
      } else if (verb == "status") {
        printStatus(answer.contains("status") ? answer["status"] : answer);
      } else if (verb == "history") {
        const auto& revs = answer.contains("history") ? answer["history"] : answer;
        if (revs.is_array()) {
          if (revs.empty()) std::printf("no revision committed yet\n");
          for (const auto& r : revs) printRevision(r);
        } else {
          std::printf("%s\n", answer.dump(2).c_str());
        }
      } else {
        std::printf("%s\n", answer.value("message", std::string("ok")).c_str());
        if (answer.contains("status")) printStatus(answer["status"]);
      }
      return 0;
    });
  }
  return out;
}

}  // namespace spancal::cli
