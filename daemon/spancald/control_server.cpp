#include "daemon/spancald/control_server.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <spdlog/spdlog.h>

#include "calib/core/error.hpp"

namespace spancal::daemon {

namespace {

constexpr std::size_t kMaxBacklog = 4 * 1024 * 1024;

nlohmann::json error(const std::string& what) { return {{"ok", false}, {"error", what}}; }

}  // namespace

bool peerAllowed(const PeerCredentials& p, const ControlConfig& cfg, uid_t service_uid) {
  if (p.uid == 0 || p.uid == service_uid) return true;
  if (std::find(cfg.allowed_uids.begin(), cfg.allowed_uids.end(), p.uid) != cfg.allowed_uids.end())
    return true;
  return std::find(cfg.allowed_gids.begin(), cfg.allowed_gids.end(), p.gid) !=
         cfg.allowed_gids.end();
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
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (listen_fd_ < 0) throw InputError(path + ": socket: " + std::strerror(errno));
  ::unlink(path.c_str());  // a socket file left by a previous run
  // Bind under a restrictive umask so the socket never exists with a wider mode.
  const mode_t old = ::umask(0117);
  const int b = ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  ::umask(old);
  if (b != 0 || ::chmod(path.c_str(), 0660) != 0 || ::listen(listen_fd_, 16) != 0) {
    const std::string why = std::strerror(errno);
    ::close(listen_fd_);
    throw InputError(path + ": cannot listen: " + why);
  }
  wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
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
  ::unlink(config_.socket.c_str());
}

ControlServer::Counters ControlServer::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

void ControlServer::broadcast(const nlohmann::json& event) {
  {
    std::lock_guard lock(mutex_);
    pending_.push_back(event.dump() + "\n");
  }
  const std::uint64_t one = 1;
  [[maybe_unused]] auto n = ::write(wake_fd_, &one, sizeof one);
}

void ControlServer::queue(Client& c, const nlohmann::json& j) {
  c.out += j.dump() + "\n";
  if (c.out.size() > kMaxBacklog) {
    spdlog::warn("control: peer pid {} uid {} does not read its answers; dropped", c.peer.pid,
                 c.peer.uid);
    c.out.clear();
    c.closing = true;
  }
}

void ControlServer::acceptOne() {
  const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
  if (fd < 0) return;
  ucred cred{};
  socklen_t len = sizeof cred;
  Client c;
  c.fd = fd;
  if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) != 0) {
    ::close(fd);
    return;
  }
  c.peer = {cred.pid, cred.uid, cred.gid};
  if (!peerAllowed(c.peer, config_, service_uid_)) {
    {
      std::lock_guard lock(mutex_);
      ++counters_.refused_peers;
    }
    spdlog::warn("control: refused peer pid {} uid {} gid {}: not in the allowed users or groups",
                 c.peer.pid, c.peer.uid, c.peer.gid);
    const std::string line =
        error("permission denied: uid " + std::to_string(c.peer.uid) + " gid " +
              std::to_string(c.peer.gid) + " may not control spancald")
            .dump() +
        "\n";
    [[maybe_unused]] auto n = ::send(fd, line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    ::close(fd);
    return;
  }
  {
    std::lock_guard lock(mutex_);
    ++counters_.accepted;
  }
  clients_.push_back(std::move(c));
}

void ControlServer::handleLine(Client& c, const std::string& line) {
  nlohmann::json req;
  try {
    req = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception& e) {
    std::lock_guard lock(mutex_);
    ++counters_.malformed;
    queue(c, error(std::string("malformed request (not JSON): ") + e.what()));
    return;
  }
  if (!req.is_object() || !req.contains("cmd") || !req["cmd"].is_string()) {
    std::lock_guard lock(mutex_);
    ++counters_.malformed;
    queue(c, error("malformed request: expected an object with a string \"cmd\""));
    return;
  }
  {
    std::lock_guard lock(mutex_);
    ++counters_.requests;
  }
  if (req["cmd"] == "watch") {
    c.watching = true;
    queue(c, {{"ok", true}, {"watching", true}});
    return;
  }
  nlohmann::json answer;
  try {
    answer = handler_(req, c.peer);
  } catch (const std::exception& e) {
    answer = error(e.what());
  }
  queue(c, answer);
}

void ControlServer::readFrom(Client& c) {
  char buf[8192];
  for (;;) {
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
    for (ssize_t i = 0; i < n; ++i) {
      const char ch = buf[i];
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
  for (;;) {
    std::vector<std::string> events;
    {
      std::lock_guard lock(mutex_);
      if (stop_) return;
      events.swap(pending_);
    }
    for (auto& c : clients_)
      if (c.watching)
        for (const auto& e : events) {
          c.out += e;
          if (c.out.size() > kMaxBacklog) {
            c.out.clear();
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
    std::vector<pollfd> fds{{listen_fd_, POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    for (const auto& c : clients_)
      fds.push_back(
          {c.fd, static_cast<short>((c.closing ? 0 : POLLIN) | (c.out.empty() ? 0 : POLLOUT)), 0});
    if (::poll(fds.data(), fds.size(), 1000) < 0 && errno != EINTR) return;
    if (fds[1].revents & POLLIN) {
      std::uint64_t v;
      [[maybe_unused]] auto n = ::read(wake_fd_, &v, sizeof v);
    }
    const std::size_t n_clients = clients_.size();
    for (std::size_t i = 0; i < n_clients; ++i) {
      const short re = fds[i + 2].revents;
      if (re & (POLLIN | POLLHUP | POLLERR)) readFrom(clients_[i]);
    }
    if (fds[0].revents & POLLIN) acceptOne();
  }
}

}  // namespace spancal::daemon
