#pragma once
// The control socket: a Unix stream socket (mode 0660) carrying JSON lines, one request per
// line, one answer line per request: {"cmd": "status"} -> {"ok": true, ...} or
// {"ok": false, "error": "..."}. docs/daemon.md lists the commands.
//
// Robustness (docs/reliability.md): each peer is checked with SO_PEERCRED when it connects
// (root, the service's own uid, the configured uids, and a peer whose primary or supplementary
// group — SO_PEERGROUPS and the group database — is configured are let in; anyone else gets
// one error line and is closed). Every line is handled inside one boundary: a line longer than
// max_message_bytes, one that is not a strict JSON object with a string "cmd" (invalid UTF-8,
// a key twice, too deep), or a handler that throws gets an error line, and answers are dumped
// with invalid UTF-8 replaced, so no byte a peer sends can end the thread or the service.
// Bounded, and the operator always gets an answer: at most max_connections at once; when they
// are all taken a new connection makes room by closing the connection whose last complete
// request line is oldest (watchers excepted; each closed one is told why), and only when every
// other slot was taken in the same poll round is the new one refused. At the process's
// descriptor limit a reserve descriptor is spent to say so, never a busy loop. A connection
// that completes no line for idle_timeout is closed (watchers excepted): idleness counts from
// the last newline, so a byte now and then does not keep it. Reading is capped per poll round so
// one peer cannot starve the rest, and a peer that does not read its answers is dropped once
// its output backlog exceeds a bound.
// "watch" turns a connection into a subscriber: it then receives every broadcast() event. At
// most min(max_watchers, max_connections - 1) watch at once; one more is refused and stays a
// plain connection, so watchers never hold every slot.
// One thread polls the listening socket and every connection; the handler runs on it.
#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/common/config.hpp"
#include "daemon/common/socket_path.hpp"

namespace spancal::daemon {

struct PeerCredentials {
  pid_t pid = 0;
  uid_t uid = 0;
  gid_t gid = 0;
  std::vector<gid_t> groups;  // supplementary: the peer's own and its user's in the database
};

// The supplementary groups of a connected peer: SO_PEERGROUPS (the process's groups at
// connect) and getgrouplist() of its uid (the group database, so a user added to a group is
// let in without logging in again).
std::vector<gid_t> peerGroups(int fd, uid_t uid, gid_t gid);

// One request line -> the request object, or nullopt with `error` set (never throws).
std::optional<nlohmann::json> parseRequestLine(const std::string& line, std::string& error);

// An answer line: JSON with invalid UTF-8 replaced (U+FFFD), newline-terminated.
std::string answerLine(const nlohmann::json& j);

// True when the peer may control the service (the rule above).
bool peerAllowed(const PeerCredentials& peer, const ControlConfig& cfg, uid_t service_uid);

class ControlServer {
 public:
  using Handler =
      std::function<nlohmann::json(const nlohmann::json& request, const PeerCredentials& peer)>;
  // Binds (replacing only a stale socket: clearStaleSocket), sets mode 0660, starts the poll
  // thread. Throws InputError naming the path.
  ControlServer(ControlConfig config, Handler handler);
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  // Sends one event line to every watching connection (any thread).
  void broadcast(const nlohmann::json& event);
  struct Counters {
    std::uint64_t accepted = 0, refused_peers = 0, requests = 0, malformed = 0, oversized = 0,
                  refused_full = 0, idle_closed = 0, handler_errors = 0, evicted = 0,
                  refused_watchers = 0;
  };
  Counters counters() const;

 private:
  std::size_t connections() const;  // open now

  struct Client {
    int fd = -1;
    std::chrono::steady_clock::time_point last_line;  // last complete line, or the accept
    std::uint64_t round = 0;                          // the poll round it was accepted in
    bool spoke = false;                               // has sent a complete line
    PeerCredentials peer;
    std::string in, out;
    bool skipping = false;  // inside an oversized line, dropping bytes up to its newline
    bool watching = false;
    bool closing = false;  // close once `out` is flushed
  };
  void loop();
  void acceptPending();
  bool acceptOne();  // false: nothing (more) to accept now
  bool makeRoom();   // closes the longest-idle plain connection; false: none may be closed
  std::size_t watchers() const;
  std::size_t watcherLimit() const;
  void refuse(int fd, const std::string& why);
  void readFrom(Client& c);
  void handleLine(Client& c, const std::string& line);
  void flush(Client& c);
  void queue(Client& c, const nlohmann::json& j);

  ControlConfig config_;
  Handler handler_;
  uid_t service_uid_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;
  int reserve_fd_ = -1;              // spent to answer one connection at the descriptor limit
  std::pair<dev_t, ino_t> bound_{};  // the socket file bound, removed at the end if still there
  std::chrono::steady_clock::time_point accept_paused_until_{};
  std::vector<Client> clients_;  // poll thread only
  std::uint64_t round_ = 0;      // poll rounds so far (poll thread only)
  std::chrono::steady_clock::time_point last_full_log_{};
  std::atomic<std::size_t> open_{0};
  mutable std::mutex mutex_;  // guards pending_ and counters_
  std::vector<std::string> pending_;
  Counters counters_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace spancal::daemon
