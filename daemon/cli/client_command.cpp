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
    if (g["coverage_hints"].empty())
      std::printf("coverage: complete\n");
    else
      for (const auto& h : g["coverage_hints"])
        if (h.is_string()) std::printf("coverage: %s\n", h.get<std::string>().c_str());
  }
}

void printStatus(const nlohmann::json& status) {
  if (!status.is_object()) return;
  const auto str = [&](const char* k) {
    return status.contains(k) && status[k].is_string() ? status[k].get<std::string>()
                                                       : std::string();
  };
  std::printf("phase: %s", str("phase").c_str());
  if (status.contains("placement") && status.contains("placements"))
    std::printf("  placement %s of %s", status["placement"].dump().c_str(),
                status["placements"].dump().c_str());
  if (!str("prompt").empty()) {
    std::printf("\nnext: %s", str("prompt").c_str());
    if (!str("group").empty()) std::printf(" (group %s)", str("group").c_str());
    if (status.contains("expected_cameras") && !status["expected_cameras"].empty())
      std::printf(", seen by %s", joined(status["expected_cameras"], ", ").c_str());
  }
  std::printf("\n");
  if (status.contains("last_views"))
    std::printf("last views: %s\n", status["last_views"].dump().c_str());
  if (status.contains("guidance") && str("phase") != "idle") printGuidance(status["guidance"]);
  if (status.contains("committed_revision"))
    std::printf("committed revision: %s\n", status["committed_revision"].dump().c_str());
}

}  // namespace

std::vector<std::pair<CLI::App*, Runner>> addClientCommands(CLI::App& app) {
  std::vector<std::pair<CLI::App*, Runner>> out;
  auto socket = std::make_shared<std::string>(kDefaultSocket);
  auto format = std::make_shared<std::string>("yaml");
  const char* simple[][2] = {
      {"status", "Show the service's state"},
      {"start", "Start a calibration session"},
      {"confirm", "Confirm the current placement (as the foot switch does)"},
      {"abort", "Abort the session; the committed extrinsics stay"},
      {"retry", "Redo the last placement"},
      {"commit", "Commit a solved session that passed its gates (auto_commit = false)"},
      {"history", "List the committed revisions"},
      {"export", "Print the committed extrinsics (--format yaml|json|kalibr)"},
      {"watch", "Follow the session's events until it ends"}};
  for (const auto& [name, help] : simple) {
    auto* cmd = app.add_subcommand(name, help);
    cmd->add_option("--socket", *socket, "spancald's control socket");
    const std::string verb = name;
    if (verb == "export")
      cmd->add_option("--format", *format, "yaml, json or kalibr")
          ->check(CLI::IsMember({"yaml", "json", "kalibr"}));
    out.emplace_back(cmd, [socket, format, verb]() {
      ControlConnection c(*socket);
      nlohmann::json request{{"cmd", verb}};
      if (verb == "export") request["format"] = *format;
      c.send(request);
      nlohmann::json answer = c.receive();
      const bool ok = answer.value("ok", false);
      if (!ok) {
        std::fprintf(
            stderr, "spancal: %s refused: %s\n", verb.c_str(),
            answer.value("error", answer.value("message", std::string("no reason given"))).c_str());
        if (answer.contains("status")) printStatus(answer["status"]);
        return 1;
      }
      if (verb == "export") {
        std::fputs(answer.value("content", std::string()).c_str(), stdout);
      } else if (verb == "history" || verb == "status") {
        if (verb == "status")
          printStatus(answer.contains("status") ? answer["status"] : answer);
        else
          std::printf("%s\n", answer.dump(2).c_str());
      } else if (verb == "watch") {
        for (;;) {  // until the session ends or the service closes the connection
          const nlohmann::json event = c.receive(-1);
          std::printf("%s\n", event.dump().c_str());
          const std::string kind = event.value("event", std::string());
          if (kind == "shot" && event.contains("guidance")) printGuidance(event["guidance"]);
          if (kind == "shot") {
            const std::string m = event.value("message", std::string());
            if (const auto n = m.find("Next: "); n != std::string::npos)
              std::printf("next: %s\n", m.substr(n + 6).c_str());
            else if (!event.value("accepted", false))
              std::printf("next: take the same shot again\n");
          }
          std::fflush(stdout);
          if (event.value("event", std::string()) == "ended") break;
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
