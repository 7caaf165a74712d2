// GVCP ACTION_CMD encoder, byte for byte, and the sender against a UDP listener on loopback.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <thread>

#include "acquire/action_command.hpp"
#include "acquire/errors.hpp"

namespace spancal::acquire {
namespace {

TEST(ActionCommand, EncodesUnscheduledCommandByteForByte) {
  ActionCommand c;
  c.device_key = 0x11223344;
  c.group_key = 0x00000001;
  c.group_mask = 0xffffffff;
  c.request_id = 0x0102;
  const std::vector<std::uint8_t> want = {0x42, 0x00, 0x01, 0x00, 0x00,
                                          0x0c, 0x01, 0x02,  // key, flags, ACTION_CMD, len 12, id
                                          0x11, 0x22, 0x33, 0x44,   // device key
                                          0x00, 0x00, 0x00, 0x01,   // group key
                                          0xff, 0xff, 0xff, 0xff};  // group mask
  EXPECT_EQ(encode_action_command(c), want);
}

TEST(ActionCommand, EncodesScheduledCommandWithAckByteForByte) {
  ActionCommand c;
  c.device_key = 1;
  c.group_key = 2;
  c.group_mask = 4;
  c.action_time = 0x0102030405060708ull;
  c.ack_required = true;
  c.request_id = 0xbeef;
  const std::vector<std::uint8_t> want = {0x42, 0x81, 0x01, 0x00, 0x00, 0x14, 0xbe, 0xef, 0, 0,
                                          0,    1,    0,    0,    0,    2,    0,    0,    0, 4,
                                          1,    2,    3,    4,    5,    6,    7,    8};
  EXPECT_EQ(encode_action_command(c), want);
}

TEST(ActionCommand, RequestIdZeroIsRefused) {
  ActionCommand c;
  c.request_id = 0;
  EXPECT_THROW(encode_action_command(c), ConfigError);
}

TEST(ActionCommand, DecodesAckAndRejectsOtherPackets) {
  const std::uint8_t ack[] = {0x00, 0x00, 0x01, 0x01, 0x00, 0x00, 0x12, 0x34};
  auto a = decode_action_ack(ack);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->status, 0);
  EXPECT_EQ(a->ack_id, 0x1234);
  const std::uint8_t readreg_ack[] = {0x00, 0x00, 0x00, 0x81, 0x00, 0x04, 0x12, 0x34};
  EXPECT_FALSE(decode_action_ack(readreg_ack));
  EXPECT_FALSE(decode_action_ack(std::span<const std::uint8_t>(ack, 4)));
}

TEST(ActionCommand, BadDestinationIsAConfigError) {
  EXPECT_THROW(ActionCommandSender({"camera-1"}), ConfigError);
  EXPECT_THROW(ActionCommandSender({}), ConfigError);
}

// A UDP listener on 127.0.0.1:<ephemeral> plays the camera: checks the datagram and answers
// with an ACTION_ACK echoing the request id.
TEST(ActionCommand, SenderDeliversExactBytesAndCountsAcks) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  const std::uint16_t port = ntohs(addr.sin_port);

  std::vector<std::vector<std::uint8_t>> received;
  std::thread camera([&] {
    for (int k = 0; k < 2; ++k) {
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, 2000) <= 0) return;
      std::uint8_t buf[128];
      sockaddr_in from{};
      socklen_t fl = sizeof from;
      const ssize_t n = recvfrom(fd, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &fl);
      received.emplace_back(buf, buf + n);
      if (n >= 8 && (buf[1] & kGvcpFlagAckRequired)) {
        const std::uint8_t ack[] = {0, 0, 0x01, 0x01, 0, 0, buf[6], buf[7]};
        sendto(fd, ack, sizeof ack, 0, reinterpret_cast<sockaddr*>(&from), fl);
      }
    }
  });

  ActionCommandSender sender({"127.0.0.1"}, port);
  ActionCommand c;
  c.device_key = 0xcafe0001;
  c.group_key = 7;
  c.group_mask = 0x10;
  const auto r1 = sender.send(c);  // no ack requested
  c.ack_required = true;
  const auto r2 = sender.send(c, 1, std::chrono::milliseconds(2000));
  camera.join();
  close(fd);

  EXPECT_EQ(r1.request_id, 1);
  EXPECT_EQ(r1.acks, 0);
  EXPECT_EQ(r2.request_id, 2);
  EXPECT_EQ(r2.acks, 1);
  ASSERT_EQ(received.size(), 2u);
  const std::vector<std::uint8_t> want1 = {0x42, 0x00, 0x01, 0x00, 0x00, 0x0c, 0x00,
                                           0x01, 0xca, 0xfe, 0x00, 0x01, 0,    0,
                                           0,    7,    0,    0,    0,    0x10};
  EXPECT_EQ(received[0], want1);
  std::vector<std::uint8_t> want2 = want1;
  want2[1] = 0x01;
  want2[7] = 0x02;
  EXPECT_EQ(received[1], want2);
}

}  // namespace
}  // namespace spancal::acquire
