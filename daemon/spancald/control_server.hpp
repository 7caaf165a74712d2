#pragma once
// The control socket: a Unix stream socket (mode 0660) carrying JSON lines, one request per
// line, one answer line per request: {"cmd": "status"} -> {"ok": true, ...} or
// {"ok": false, "error": "..."}. docs/daemon.md lists the commands.
//
// Robustness: each peer is checked with SO_PEERCRED when it connects (root, the service's own
// uid, and the configured uids and primary gids are let in; anyone else gets one error line
// and is closed). A line longer than max_message_bytes is answered with an error and skipped
// up to its newline; a line that is not a JSON object with a string "cmd" is answered with an
// error; either way the connection stays open and the service is unaffected. A peer that does
// not read its answers is dropped once its output backlog exceeds a bound.
// "watch" turns a connection into a subscriber: it then receives every broadcast() event.
// One thread polls the listening socket and every connection; the handler runs on it.
#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/spancald/config.hpp"

namespace spancal::daemon {

struct PeerCredentials {
  pid_t pid = 0;
  uid_t uid = 0;
  gid_t gid = 0;
};

// True when the peer may control the service (the rule above).
bool peerAllowed(const PeerCredentials& peer, const ControlConfig& cfg, uid_t service_uid);

class ControlServer {
 public:
  using Handler =
      std::function<nlohmann::json(const nlohmann::json& request, const PeerCredentials& peer)>;
  // Binds (replacing a stale socket file), sets mode 0660, starts the poll thread.
  // Throws InputError naming the path.
  ControlServer(ControlConfig config, Handler handler);
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  // Sends one event line to every watching connection (any thread).
  void broadcast(const nlohmann::json& event);
  struct Counters {
    std::uint64_t accepted = 0, refused_peers = 0, requests = 0, malformed = 0, oversized = 0;
  };
  Counters counters() const;

 private:
  struct Client {
    int fd = -1;
    PeerCredentials peer;
    std::string in, out;
    bool skipping = false;  // inside an oversized line, dropping bytes up to its newline
    bool watching = false;
    bool closing = false;  // close once `out` is flushed
  };
  void loop();
  void acceptOne();
  void readFrom(Client& c);
  void handleLine(Client& c, const std::string& line);
  void flush(Client& c);
  void queue(Client& c, const nlohmann::json& j);

  ControlConfig config_;
  Handler handler_;
  uid_t service_uid_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;
  std::vector<Client> clients_;  // poll thread only
  mutable std::mutex mutex_;     // guards pending_ and counters_
  std::vector<std::string> pending_;
  Counters counters_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace spancal::daemon
