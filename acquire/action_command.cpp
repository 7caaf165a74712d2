#include "acquire/action_command.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "acquire/clock.hpp"
#include "acquire/errors.hpp"

namespace spancal::acquire {
namespace {

void put16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v & 0xff));
}

void put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  put16(out, static_cast<std::uint16_t>(v >> 16));
  put16(out, static_cast<std::uint16_t>(v & 0xffff));
}

std::uint16_t get16(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::uint16_t>((b[at] << 8) | b[at + 1]);
}

}  // namespace

std::vector<std::uint8_t> encode_action_command(const ActionCommand& cmd) {
  if (cmd.request_id == 0) {
    throw ConfigError("GVCP request id 0 is reserved: action commands need a non-zero id");
  }
  std::vector<std::uint8_t> out;
  out.reserve(28);
  std::uint8_t flags = 0;
  if (cmd.ack_required) flags |= kGvcpFlagAckRequired;
  if (cmd.action_time) flags |= kGvcpFlagScheduled;
  out.push_back(kGvcpKey);
  out.push_back(flags);
  put16(out, kGvcpActionCmd);
  put16(out, cmd.action_time ? 20 : 12);
  put16(out, cmd.request_id);
  put32(out, cmd.device_key);
  put32(out, cmd.group_key);
  put32(out, cmd.group_mask);
  if (cmd.action_time) {
    put32(out, static_cast<std::uint32_t>(*cmd.action_time >> 32));
    put32(out, static_cast<std::uint32_t>(*cmd.action_time & 0xffffffffu));
  }
  return out;
}

std::optional<ActionAck> decode_action_ack(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < 8 || get16(bytes, 2) != kGvcpActionAck) return std::nullopt;
  return ActionAck{get16(bytes, 0), get16(bytes, 6)};
}

ActionCommandSender::ActionCommandSender(std::vector<std::string> destinations, std::uint16_t port)
    : destinations_(std::move(destinations)), port_(port) {
  if (destinations_.empty()) {
    throw ConfigError("action command: no destination address configured");
  }
  for (const auto& d : destinations_) {
    in_addr a{};
    if (inet_pton(AF_INET, d.c_str(), &a) != 1) {
      throw ConfigError("action command destination '" + d + "' is not a dotted IPv4 address");
    }
  }
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw DeviceError(std::string("action command socket: ") + std::strerror(errno));
  int one = 1;
  setsockopt(fd_, SOL_SOCKET, SO_BROADCAST, &one, sizeof one);
}

ActionCommandSender::~ActionCommandSender() {
  if (fd_ >= 0) close(fd_);
}

ActionCommandSender::Result ActionCommandSender::send(ActionCommand cmd, int expected_acks,
                                                      std::chrono::milliseconds ack_timeout) {
  cmd.request_id = next_id_;
  next_id_ = static_cast<std::uint16_t>(next_id_ == 0xffff ? 1 : next_id_ + 1);
  const auto bytes = encode_action_command(cmd);
  for (const auto& d : destinations_) {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(port_);
    inet_pton(AF_INET, d.c_str(), &to.sin_addr);
    if (sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to),
               sizeof to) != static_cast<ssize_t>(bytes.size())) {
      throw DeviceError("action command to " + d + ":" + std::to_string(port_) +
                        " failed: " + std::strerror(errno));
    }
  }
  Result r;
  r.request_id = cmd.request_id;
  if (!cmd.ack_required || expected_acks <= 0) return r;
  const std::int64_t deadline = monotonic_ns() + ack_timeout.count() * 1'000'000;
  while (r.acks + r.failed_acks < expected_acks) {
    const std::int64_t left_ms = (deadline - monotonic_ns()) / 1'000'000;
    if (left_ms <= 0) break;
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left_ms)) <= 0) break;
    std::uint8_t buf[64];
    const ssize_t n = recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) continue;
    const auto ack = decode_action_ack(std::span<const std::uint8_t>(buf, std::size_t(n)));
    if (!ack || ack->ack_id != cmd.request_id) continue;  // stale or foreign datagram
    (ack->status == 0 ? r.acks : r.failed_acks)++;
  }
  return r;
}

}  // namespace spancal::acquire
