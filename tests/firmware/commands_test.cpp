// The firmware's command parser in simavr: START, STOP, IDENTIFY and SET_RATE are
// ACKed and act; bad rates, unknown types and wrong lengths get their status; garbage
// on the line never stops a later command from working.
#include <gtest/gtest.h>

#include <initializer_list>
#include <random>

#include "firmware/simulated_puppet.hpp"

namespace puppetsearch::firmware_test {
namespace {

std::vector<uint8_t> rate_body(uint16_t hz) {
  std::vector<uint8_t> body(2);
  puppet_put_u16(body.data(), hz);
  return body;
}

class FirmwareCommands : public ::testing::Test {
 protected:
  FirmwareCommands() : puppet(PUPPET_FIRMWARE_ELF, true) {
    EXPECT_TRUE(puppet.run_until_packet(PUPPET_SAMPLE, 1.0));
    puppet.take_packets();
  }

  // Sends a command (after a 0x00 that ends any partial frame, as a host should) and
  // runs until its ACK; returns everything received meanwhile and the ACK.
  std::vector<Packet> command(uint8_t type, uint16_t sequence, Ack& ack,
                              const std::vector<uint8_t>& body = {}) {
    puppet.send_bytes({0});
    puppet.send_command(type, sequence, body);
    EXPECT_TRUE(puppet.run_until_packet(PUPPET_ACK, 0.1)) << "no ACK for type " << int(type);
    auto packets = puppet.take_packets();
    auto acks = acks_in(packets);
    EXPECT_EQ(acks.size(), 1u);
    if (!acks.empty()) ack = acks.front();
    EXPECT_EQ(ack.sequence, sequence) << "the ACK echoes the command's number";
    EXPECT_EQ(ack.command, type);
    return packets;
  }

  // The mean sample period over `seconds` on the device clock, in microseconds.
  double mean_period_us(double seconds, size_t* count = nullptr) {
    puppet.run_for(seconds);
    auto samples = samples_in(puppet.take_packets());
    if (count) *count = samples.size();
    if (samples.size() < 2) return 0;
    return static_cast<double>(samples.back().time_us - samples.front().time_us) /
           static_cast<double>(samples.size() - 1);
  }

  SimulatedPuppet puppet;
};

TEST_F(FirmwareCommands, StopHaltsAndStartResumesTheStream) {
  Ack ack;
  command(PUPPET_CMD_STOP, 7, ack);
  EXPECT_EQ(ack.status, PUPPET_ACK_OK);
  puppet.run_for(0.02);  // a sample already under way may still come out
  puppet.take_packets();
  puppet.run_for(0.2);
  EXPECT_TRUE(samples_in(puppet.take_packets()).empty());

  command(PUPPET_CMD_START, 8, ack);
  EXPECT_EQ(ack.status, PUPPET_ACK_OK);
  size_t count = 0;
  EXPECT_NEAR(mean_period_us(0.2, &count), 1e6 / 60.0, 1.0);
  EXPECT_GE(count, 11u);
  EXPECT_EQ(puppet.bad_frames(), 0);
}

TEST_F(FirmwareCommands, IdentifyIsAckedThenAnsweredWithHello) {
  Ack ack;
  auto packets = command(PUPPET_CMD_IDENTIFY, 0xBEEF, ack);
  EXPECT_EQ(ack.status, PUPPET_ACK_OK);
  ASSERT_TRUE(puppet.run_until_packet(PUPPET_HELLO, 0.05));
  auto later = puppet.take_packets();
  packets.insert(packets.end(), later.begin(), later.end());
  auto hellos = hellos_in(packets);
  ASSERT_EQ(hellos.size(), 1u);
  EXPECT_EQ(hellos[0].flags, PUPPET_FLAG_IMU_PRESENT | PUPPET_FLAG_STREAMING);
  EXPECT_EQ(hellos[0].rate_hz, 60u);

  command(PUPPET_CMD_STOP, 0xBEF0, ack);
  command(PUPPET_CMD_IDENTIFY, 0xBEF1, ack);
  ASSERT_TRUE(puppet.run_until_packet(PUPPET_HELLO, 0.05));
  hellos = hellos_in(puppet.take_packets());
  ASSERT_EQ(hellos.size(), 1u);
  EXPECT_EQ(hellos[0].flags, PUPPET_FLAG_IMU_PRESENT) << "stopped: no STREAMING flag";
}

TEST_F(FirmwareCommands, SetRateChangesThePeriodInSimulatedTime) {
  Ack ack;
  // 100 Hz; 200 Hz, the fastest, where a frame takes 83% of the line; 10 Hz, whose
  // 100 ms period spans three wraps of the 16-bit timer.
  for (uint16_t hz : std::initializer_list<uint16_t>{100, 200, 10}) {
    command(PUPPET_CMD_SET_RATE, hz, ack, rate_body(hz));
    EXPECT_EQ(ack.status, PUPPET_ACK_OK);
    puppet.run_for(0.15);
    puppet.take_packets();
    size_t count = 0;
    const double seconds = hz == 10 ? 0.65 : 0.3;
    EXPECT_NEAR(mean_period_us(seconds, &count), 1e6 / hz, 1.0) << hz << " Hz";
    EXPECT_GE(count, static_cast<size_t>(seconds * hz) - 1) << hz << " Hz";
  }
  command(PUPPET_CMD_IDENTIFY, 1, ack);
  ASSERT_TRUE(puppet.run_until_packet(PUPPET_HELLO, 0.05));
  EXPECT_EQ(hellos_in(puppet.take_packets()).at(0).rate_hz, 10u);
  EXPECT_EQ(puppet.bad_frames(), 0);
}

TEST_F(FirmwareCommands, FastestRateLosesNoSamples) {
  Ack ack;
  command(PUPPET_CMD_SET_RATE, 3, ack, rate_body(PUPPET_MAX_RATE_HZ));
  puppet.run_for(0.05);
  puppet.take_packets();
  puppet.reset_load_meter();
  puppet.run_for(0.3);
  auto packets = of_type(puppet.take_packets(), PUPPET_SAMPLE);
  ASSERT_GE(packets.size(), 59u);
  for (size_t i = 1; i < packets.size(); ++i) {
    EXPECT_EQ(packets[i].sequence(), static_cast<uint16_t>(packets[i - 1].sequence() + 1));
  }
  std::printf("200 Hz: awake %.1f%%\n", 100.0 * puppet.awake_fraction());
}

TEST_F(FirmwareCommands, SlowestRateIsAccepted) {
  Ack ack;
  command(PUPPET_CMD_SET_RATE, 4, ack, rate_body(1));
  EXPECT_EQ(ack.status, PUPPET_ACK_OK);
  puppet.run_for(0.05);  // the 60 Hz sample already under way
  puppet.take_packets();
  size_t count = 0;
  EXPECT_NEAR(mean_period_us(3.1, &count), 1e6, 1.0) << "a period of 30 timer wraps";
  EXPECT_EQ(count, 3u);
}

TEST_F(FirmwareCommands, OutOfRangeRateIsRefusedAndChangesNothing) {
  Ack ack;
  for (uint16_t hz : std::initializer_list<uint16_t>{0, PUPPET_MAX_RATE_HZ + 1, 0xFFFF}) {
    command(PUPPET_CMD_SET_RATE, static_cast<uint16_t>(100 + hz), ack, rate_body(hz));
    EXPECT_EQ(ack.status, PUPPET_ACK_BAD_ARGUMENT) << hz << " Hz";
  }
  EXPECT_NEAR(mean_period_us(0.2), 1e6 / 60.0, 1.0);
}

TEST_F(FirmwareCommands, WrongLengthAndUnknownTypeGetTheirStatus) {
  Ack ack;
  command(PUPPET_CMD_SET_RATE, 20, ack, {60});  // one byte where two belong
  EXPECT_EQ(ack.status, PUPPET_ACK_BAD_ARGUMENT);
  command(PUPPET_CMD_START, 21, ack, {1, 2, 3});
  EXPECT_EQ(ack.status, PUPPET_ACK_BAD_ARGUMENT);
  command(0x7E, 22, ack);
  EXPECT_EQ(ack.status, PUPPET_ACK_UNKNOWN_COMMAND);
  command(PUPPET_SAMPLE, 23, ack);  // a device-to-host type is no command either
  EXPECT_EQ(ack.status, PUPPET_ACK_UNKNOWN_COMMAND);
}

TEST_F(FirmwareCommands, GarbageOnTheLineDoesNotBreakTheParser) {
  std::mt19937 random(5);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<uint8_t> noise(400);
  for (auto& b : noise) b = static_cast<uint8_t>(byte(random));
  puppet.send_bytes(noise);
  // A frame longer than any command, with no delimiter for 300 bytes.
  puppet.send_bytes(std::vector<uint8_t>(300, 0x55));
  // A good STOP frame with one flipped bit: the CRC must reject it.
  uint8_t packet[PUPPET_MAX_PACKET], frame[PUPPET_MAX_FRAME];
  puppet_put_header(packet, PUPPET_CMD_STOP, 99);
  size_t length = puppet_frame_packet(packet, 0, frame);
  frame[2] ^= 0x10;
  puppet.send_bytes({0});
  puppet.send_bytes(std::vector<uint8_t>(frame, frame + length));
  // Half a frame, cut off by a delimiter.
  puppet.send_bytes({0x03, 0x11, 0x22, 0});
  puppet.run_for(0.2);
  auto packets = puppet.take_packets();
  EXPECT_TRUE(acks_in(packets).empty()) << "garbage must never look like a command";
  EXPECT_GE(samples_in(packets).size(), 10u) << "streaming went on (the STOP was corrupt)";

  Ack ack;
  command(PUPPET_CMD_SET_RATE, 500, ack, rate_body(120));
  EXPECT_EQ(ack.status, PUPPET_ACK_OK);
  command(PUPPET_CMD_IDENTIFY, 501, ack);
  EXPECT_EQ(ack.status, PUPPET_ACK_OK);
  puppet.run_for(0.05);
  puppet.take_packets();
  EXPECT_NEAR(mean_period_us(0.2), 1e6 / 120.0, 1.0);
  EXPECT_EQ(puppet.bad_frames(), 0);
}

}  // namespace
}  // namespace puppetsearch::firmware_test
