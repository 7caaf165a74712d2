#pragma once
// GigE Vision action command (GVCP ACTION_CMD, GigE Vision 2.0 section 16.3 / 18).
// Aravis has no API for it, so the packet is built here: an 8-byte GVCP command header
// (key 0x42, flags, command 0x0100, payload length, request id; big-endian) followed by
// device_key, group_key, group_mask (u32 each) and, for a scheduled action, action_time (u64).
// A camera fires when device_key equals its ActionDeviceKey, group_key its ActionGroupKey and
// group_mask AND its ActionGroupMask is non-zero.
#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace spancal::acquire {

inline constexpr std::uint16_t kGvcpPort = 3956;
inline constexpr std::uint8_t kGvcpKey = 0x42;
inline constexpr std::uint16_t kGvcpActionCmd = 0x0100;
inline constexpr std::uint16_t kGvcpActionAck = 0x0101;
inline constexpr std::uint8_t kGvcpFlagAckRequired = 0x01;  // spec bit 7 (lsb)
inline constexpr std::uint8_t kGvcpFlagScheduled = 0x80;    // spec bit 0 (msb), GEV 2.0

struct ActionCommand {
  std::uint32_t device_key = 0;
  std::uint32_t group_key = 0;
  std::uint32_t group_mask = 0;
  std::optional<std::uint64_t> action_time;  // device clock ticks; set => scheduled action
  bool ack_required = false;
  std::uint16_t request_id = 1;  // must be non-zero
};

// Pure: the datagram bytes (20, or 28 when scheduled). Throws ConfigError for request_id 0.
std::vector<std::uint8_t> encode_action_command(const ActionCommand& cmd);

struct ActionAck {
  std::uint16_t status = 0;  // 0 = success
  std::uint16_t ack_id = 0;  // echoes request_id
};

// Pure: parses an ACTION_ACK; nullopt when the bytes are not one.
std::optional<ActionAck> decode_action_ack(std::span<const std::uint8_t> bytes);

// Sends action commands over UDP (SO_BROADCAST enabled, so a destination may be a broadcast
// address). One socket for the lifetime of the sender; request ids increment per send.
class ActionCommandSender {
 public:
  // destinations: dotted IPv4 addresses (e.g. "192.168.10.255"); port normally kGvcpPort.
  ActionCommandSender(std::vector<std::string> destinations, std::uint16_t port = kGvcpPort);
  ~ActionCommandSender();
  ActionCommandSender(const ActionCommandSender&) = delete;
  ActionCommandSender& operator=(const ActionCommandSender&) = delete;

  struct Result {
    std::uint16_t request_id = 0;
    int acks = 0;         // successful acknowledgements received (only when ack requested)
    int failed_acks = 0;  // acknowledgements with a non-zero status
  };
  // Sends cmd (with the next request id) to every destination. With cmd.ack_required, waits up
  // to ack_timeout for expected_acks acknowledgements.
  Result send(ActionCommand cmd, int expected_acks = 0,
              std::chrono::milliseconds ack_timeout = std::chrono::milliseconds(0));

 private:
  int fd_ = -1;
  std::vector<std::string> destinations_;
  std::uint16_t port_;
  std::uint16_t next_id_ = 1;
};

}  // namespace spancal::acquire
