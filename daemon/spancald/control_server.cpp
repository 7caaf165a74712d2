#include "daemon/spancald/control_server.hpp"

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <pwd.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <thread>

#include <spdlog/spdlog.h>

#include "calib/core/error.hpp"
#include "calib/io/json_file.hpp"
#include "daemon/spancald/request_schema.hpp"

namespace spancal::daemon {

namespace {

constexpr std::size_t kMaxBacklog = 4 * 1024 * 1024;
constexpr std::size_t kReadPerRound = 64 * 1024;  // per connection and poll round

nlohmann::json error(const std::string& what) { return {{"ok", false}, {"error", what}}; }

bool contains(const std::vector<std::uint32_t>& v, std::uint32_t x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

}  // namespace

bool peerAllowed(const PeerCredentials& p, const ControlConfig& cfg, uid_t service_uid) {
  if (p.uid == 0 || p.uid == service_uid) return true;
  if (contains(cfg.allowed_uids, p.uid) || contains(cfg.allowed_gids, p.gid)) return true;
  return std::any_of(p.groups.begin(), p.groups.end(),
                     [&](gid_t g) { return contains(cfg.allowed_gids, g); });
}

std::vector<gid_t> peerGroups(int fd, uid_t uid, gid_t gid) {
  std::vector<gid_t> out(64);
  socklen_t len = static_cast<socklen_t>(out.size() * sizeof(gid_t));
  int r = ::getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, out.data(), &len);
  if (r != 0 && errno == ERANGE) {
    out.resize(len / sizeof(gid_t) + 1);
    len = static_cast<socklen_t>(out.size() * sizeof(gid_t));
    r = ::getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, out.data(), &len);
  }
  out.resize(r == 0 ? len / sizeof(gid_t) : 0);
  // The group database: the user's groups as configured now (usermod -aG takes effect for a
  // process only at its next login; the database says what the administrator meant).
  std::vector<char> buf(16384);
  passwd pw{};
  passwd* found = nullptr;
  if (::getpwuid_r(uid, &pw, buf.data(), buf.size(), &found) == 0 && found) {
    int n = 64;
    std::vector<gid_t> db(static_cast<std::size_t>(n));
    if (::getgrouplist(pw.pw_name, gid, db.data(), &n) < 0) {
      db.resize(static_cast<std::size_t>(n));
      ::getgrouplist(pw.pw_name, gid, db.data(), &n);
    }
    db.resize(static_cast<std::size_t>(std::max(n, 0)));
    out.insert(out.end(), db.begin(), db.end());
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::string answerLine(const nlohmann::json& j) {
  // A string built from a peer's bytes may hold invalid UTF-8: replace, never throw.
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::optional<nlohmann::json> parseRequestLine(const std::string& line, std::string& err) {
  try {
    nlohmann::json req = parseJsonStrict(line, "request");
    if (!req.is_object() || !req.contains("cmd") || !req["cmd"].is_string()) {
      err = "malformed request: expected an object with a string \"cmd\"";
      return std::nullopt;
    }
    return req;
  } catch (const std::exception& e) {
    err = std::string("malformed request (not JSON): ") + e.what();
  } catch (...) {
    err = "malformed request";
  }
  return std::nullopt;
}

ControlServer::ControlServer(ControlConfig config, Handler handler)
    : config_(std::move(config)),
      handler_(std::move(handler)),
      service_uid_(config_.service_uid ? *config_.service_uid : ::geteuid()) {
  const std::string path = config_.socket.string();
  sockaddr_un addr{};
  if (path.size() >= sizeof addr.sun_path)
    throw InputError(path + ": socket path too long (max " +
                     std::to_string(sizeof addr.sun_path - 1) + ")");
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  clearStaleSocket(path);
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (listen_fd_ < 0) throw InputError(path + ": socket: " + std::strerror(errno));
  // Bind under a restrictive umask so the socket never exists with a wider mode.
  const mode_t old = ::umask(0117);
  const int b = ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  ::umask(old);
  if (b != 0 || ::chmod(path.c_str(), 0660) != 0 || ::listen(listen_fd_, 64) != 0) {
    const std::string why = std::strerror(errno);
    ::close(listen_fd_);
    throw InputError(path + ": cannot listen: " + why);
  }
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) bound_ = {st.st_dev, st.st_ino};
  wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  reserve_fd_ = ::eventfd(0, EFD_CLOEXEC);
  thread_ = std::thread([this] { loop(); });
}

ControlServer::~ControlServer() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  const std::uint64_t one = 1;
  [[maybe_unused]] auto n = ::write(wake_fd_, &one, sizeof one);
  thread_.join();
  for (auto& c : clients_) ::close(c.fd);
  ::close(listen_fd_);
  ::close(wake_fd_);
  if (reserve_fd_ >= 0) ::close(reserve_fd_);
  // Only the socket this server bound: never a file put at the path since.
  struct stat st {};
  if (::lstat(config_.socket.c_str(), &st) == 0 && S_ISSOCK(st.st_mode) &&
      std::make_pair(st.st_dev, st.st_ino) == bound_)
    ::unlink(config_.socket.c_str());
}

ControlServer::Counters ControlServer::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

std::size_t ControlServer::connections() const { return open_.load(); }

void ControlServer::broadcast(const nlohmann::json& event) {
  {
    std::lock_guard lock(mutex_);
    pending_.push_back(answerLine(event));
  }
  const std::uint64_t one = 1;
  [[maybe_unused]] auto n = ::write(wake_fd_, &one, sizeof one);
}

void ControlServer::queue(Client& c, const nlohmann::json& j) {
  c.out += answerLine(j);
  if (c.out.size() > kMaxBacklog) {
    spdlog::warn("control: peer pid {} uid {} does not read its answers; dropped", c.peer.pid,
                 c.peer.uid);
    c.out.clear();
    c.closing = true;
  }
}

void ControlServer::refuse(int fd, const std::string& why) {
  const std::string line = answerLine(error(why));
  [[maybe_unused]] auto n = ::send(fd, line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  ::close(fd);
}

void ControlServer::acceptPending() {
  // Every connection waiting, up to a bound per round (the listen backlog is small: peers
  // left waiting there would see their connect fail or block).
  for (int k = 0; k < 256 && std::chrono::steady_clock::now() >= accept_paused_until_; ++k)
    if (!acceptOne()) return;
}

bool ControlServer::acceptOne() {
  int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
  if (fd < 0) {
    if (errno == EINTR || errno == ECONNABORTED) return true;
    if (errno != EMFILE && errno != ENFILE) return false;
    // Out of descriptors: the pending connection would keep the listening socket readable and
    // poll() spinning. Spend the reserve to tell one peer why, then pause accepting briefly.
    {
      std::lock_guard lock(mutex_);
      ++counters_.refused_full;
    }
    spdlog::warn("control: out of file descriptors ({} connections open); refusing", open_.load());
    if (reserve_fd_ >= 0) {
      ::close(reserve_fd_);
      reserve_fd_ = -1;
      fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
      if (fd >= 0) refuse(fd, "spancald is out of file descriptors; try again later");
      reserve_fd_ = ::eventfd(0, EFD_CLOEXEC);
    }
    accept_paused_until_ = std::chrono::steady_clock::now() + std::chrono::milliseconds(100);
    return false;
  }
  ucred cred{};
  socklen_t len = sizeof cred;
  Client c;
  c.fd = fd;
  c.last_line = std::chrono::steady_clock::now();
  c.round = round_;
  if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) != 0) {
    ::close(fd);
    return true;
  }
  c.peer = {cred.pid, cred.uid, cred.gid, peerGroups(fd, cred.uid, cred.gid)};
  if (!peerAllowed(c.peer, config_, service_uid_)) {
    {
      std::lock_guard lock(mutex_);
      ++counters_.refused_peers;
    }
    spdlog::warn("control: refused peer pid {} uid {} gid {}: not in the allowed users or groups",
                 c.peer.pid, c.peer.uid, c.peer.gid);
    refuse(fd, "permission denied: uid " + std::to_string(c.peer.uid) + " gid " +
                   std::to_string(c.peer.gid) +
                   " may not control spancald (neither the user nor any of its groups is allowed)");
    return true;
  }
  // Only an allowed peer may make room: one the rule refuses never closes anyone's connection.
  if (clients_.size() >= config_.max_connections && !makeRoom()) {
    {
      std::lock_guard lock(mutex_);
      ++counters_.refused_full;
    }
    refuse(fd, "too many connections (" + std::to_string(clients_.size()) +
                   " open, limit [control] max_connections = " +
                   std::to_string(config_.max_connections) + "); try again later");
    return true;
  }
  {
    std::lock_guard lock(mutex_);
    ++counters_.accepted;
  }
  clients_.push_back(std::move(c));
  open_ = clients_.size();
  // A request sent right after connect is answered now, before a later connection in this
  // round could need the slot.
  Client& added = clients_.back();
  try {
    readFrom(added);
    flush(added);
  } catch (const std::exception& e) {
    spdlog::error("control: dropping pid {}: {}", added.peer.pid, e.what());
    added.out.clear();
    added.closing = true;
  }
  return true;
}

bool ControlServer::makeRoom() {
  // The plain connection whose last complete line is oldest; one accepted in this round that
  // has sent no line yet has not had a poll round to send its request, so it is spared.
  auto victim = clients_.end();
  for (auto it = clients_.begin(); it != clients_.end(); ++it)
    if (!it->watching && (it->spoke || it->round != round_) &&
        (victim == clients_.end() || it->last_line < victim->last_line))
      victim = it;
  if (victim == clients_.end()) return false;
  const auto idle = std::chrono::duration_cast<std::chrono::seconds>(
      std::chrono::steady_clock::now() - victim->last_line);
  // Logged at most every 10 s: a flood of connections must not flood the journal too.
  const auto now = std::chrono::steady_clock::now();
  if (now - last_full_log_ > std::chrono::seconds(10)) {
    last_full_log_ = now;
    spdlog::warn(
        "control: all {} connections taken; closing the longest idle ones to make room (pid {}, "
        "{} s since its last request; {} closed so far)",
        clients_.size(), victim->peer.pid, idle.count(), counters().evicted + 1);
  }
  refuse(victim->fd,
         "too many connections (" + std::to_string(clients_.size()) +
             " open, limit [control] max_connections = " + std::to_string(config_.max_connections) +
             "): this one, " + std::to_string(idle.count()) +
             " s since its last request (the longest), is closed to make room");
  clients_.erase(victim);
  open_ = clients_.size();
  std::lock_guard lock(mutex_);
  ++counters_.evicted;
  return true;
}

std::size_t ControlServer::watchers() const {
  return static_cast<std::size_t>(
      std::count_if(clients_.begin(), clients_.end(), [](const Client& c) { return c.watching; }));
}

std::size_t ControlServer::watcherLimit() const {
  return std::min(config_.max_watchers,
                  config_.max_connections > 0 ? config_.max_connections - 1 : 0);
}

void ControlServer::handleLine(Client& c, const std::string& line) {
  // The boundary: whatever the line holds, the peer gets one answer and the thread goes on.
  try {
    std::string why;
    const std::optional<nlohmann::json> req = parseRequestLine(line, why);
    if (!req) {
      {
        std::lock_guard lock(mutex_);
        ++counters_.malformed;
      }
      queue(c, error(why));
      return;
    }
    {
      std::lock_guard lock(mutex_);
      ++counters_.requests;
    }
    if ((*req)["cmd"] == "watch") {
      if (const auto refused = checkRequest(*req)) {
        queue(c, error(*refused));
      } else if (!c.watching && watchers() >= watcherLimit()) {
        {
          std::lock_guard lock(mutex_);
          ++counters_.refused_watchers;
        }
        queue(c, error("too many watchers (" + std::to_string(watchers()) +
                       " watching, limit [control] max_watchers = " +
                       std::to_string(watcherLimit()) + "); try again later"));
      } else {
        c.watching = true;
        queue(c, {{"ok", true}, {"watching", true}});
      }
      return;
    }
    nlohmann::json answer;
    try {
      answer = handler_(*req, c.peer);
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      ++counters_.handler_errors;
      answer = error(e.what());
    }
    queue(c, answer);
  } catch (const std::exception& e) {
    spdlog::error("control: request from pid {} failed: {}", c.peer.pid, e.what());
    {
      std::lock_guard lock(mutex_);
      ++counters_.handler_errors;
    }
    c.out += answerLine(error(std::string("internal error answering the request: ") + e.what()));
  }
}

void ControlServer::readFrom(Client& c) {
  char buf[8192];
  for (std::size_t total = 0; total < kReadPerRound;) {
    const ssize_t n = ::recv(c.fd, buf, sizeof buf, 0);
    if (n == 0) {
      c.closing = true;  // answers already queued are still sent
      return;
    }
    if (n < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        c.closing = true;
        c.out.clear();
      }
      return;
    }
    total += static_cast<std::size_t>(n);
    for (ssize_t i = 0; i < n; ++i) {
      const char ch = buf[i];
      // Idleness counts from the last complete line: bytes without a newline keep nothing open.
      if (ch == '\n') {
        c.last_line = std::chrono::steady_clock::now();
        c.spoke = true;
      }
      if (c.skipping) {
        if (ch == '\n') c.skipping = false;
        continue;
      }
      if (ch == '\n') {
        std::string line;
        line.swap(c.in);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (!line.empty()) handleLine(c, line);
        continue;
      }
      c.in += ch;
      if (c.in.size() > config_.max_message_bytes) {
        c.in.clear();
        c.skipping = true;
        {
          std::lock_guard lock(mutex_);
          ++counters_.oversized;
        }
        queue(c, error("message too long: more than " + std::to_string(config_.max_message_bytes) +
                       " bytes without a newline; skipped"));
      }
    }
  }
}

void ControlServer::flush(Client& c) {
  while (!c.out.empty()) {
    const ssize_t n = ::send(c.fd, c.out.data(), c.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n <= 0) {
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
      c.out.clear();
      c.closing = true;
      return;
    }
    c.out.erase(0, static_cast<std::size_t>(n));
  }
}

void ControlServer::loop() {
  using Clock = std::chrono::steady_clock;
  for (;; ++round_) {
    std::vector<std::string> events;
    {
      std::lock_guard lock(mutex_);
      if (stop_) return;
      events.swap(pending_);
    }
    const auto now = Clock::now();
    for (auto& c : clients_) {
      if (c.watching) {
        for (const auto& e : events) {
          c.out += e;
          if (c.out.size() > kMaxBacklog) {
            c.out.clear();
            c.closing = true;
          }
        }
      } else if (!c.closing && now - c.last_line > config_.idle_timeout) {
        {
          std::lock_guard lock(mutex_);
          ++counters_.idle_closed;
        }
        c.out += answerLine(error("idle for " + std::to_string(config_.idle_timeout.count()) +
                                  " s (no complete request line); connection closed"));
        c.closing = true;
      }
    }
    for (auto& c : clients_) flush(c);
    clients_.erase(std::remove_if(clients_.begin(), clients_.end(),
                                  [](Client& c) {
                                    if (c.closing && c.out.empty()) {
                                      ::close(c.fd);
                                      return true;
                                    }
                                    return false;
                                  }),
                   clients_.end());
    open_ = clients_.size();
    const bool accepting = now >= accept_paused_until_;
    std::vector<pollfd> fds{{listen_fd_, static_cast<short>(accepting ? POLLIN : 0), 0},
                            {wake_fd_, POLLIN, 0}};
    for (const auto& c : clients_)
      fds.push_back(
          {c.fd, static_cast<short>((c.closing ? 0 : POLLIN) | (c.out.empty() ? 0 : POLLOUT)), 0});
    // Wake for the next idle deadline, the end of an accept pause, or at least every second.
    int timeout_ms = accepting ? 1000 : 100;
    if (::poll(fds.data(), fds.size(), timeout_ms) < 0 && errno != EINTR) {
      spdlog::error("control: poll failed: {}", std::strerror(errno));
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    if (fds[1].revents & POLLIN) {
      std::uint64_t v;
      [[maybe_unused]] auto n = ::read(wake_fd_, &v, sizeof v);
    }
    const std::size_t n_clients = clients_.size();
    for (std::size_t i = 0; i < n_clients; ++i) {
      const short re = fds[i + 2].revents;
      if (!(re & (POLLIN | POLLHUP | POLLERR))) continue;
      try {
        readFrom(clients_[i]);
      } catch (const std::exception& e) {
        // Out of memory or worse for this peer: drop it, keep serving the others.
        spdlog::error("control: dropping pid {}: {}", clients_[i].peer.pid, e.what());
        clients_[i].out.clear();
        clients_[i].closing = true;
      }
    }
    if (fds[0].revents & POLLIN) acceptPending();
  }
}

}  // namespace spancal::daemon
