// The frame decoder on hand-made byte streams: clean, garbage, corrupted, gaps.
#include "device/frame_decoder.hpp"

#include <gtest/gtest.h>

#include <random>

#include "device/device_test_util.hpp"

namespace ps {
namespace {

using test::append;
using test::decode_all;
using test::numbered_sample;

std::vector<std::uint8_t> stream(std::uint32_t count, std::uint16_t first_sequence = 0) {
  std::vector<std::uint8_t> bytes;
  for (std::uint32_t n = 0; n < count; ++n) {
    append(bytes, encode_sample(static_cast<std::uint16_t>(first_sequence + n), numbered_sample(n)));
  }
  return bytes;
}

void expect_sample(const DevicePacket& p, std::uint32_t n) {
  const auto s = p.sample();
  ASSERT_TRUE(s.has_value());
  const auto want = numbered_sample(n);
  EXPECT_EQ(s->time_us, want.time_us);
  for (unsigned i = 0; i < PUPPET_POT_COUNT; ++i) EXPECT_EQ(s->pots[i], want.pots[i]) << "pot " << i;
  EXPECT_EQ(s->quat[2], want.quat[2]);
}

TEST(FrameDecoder, EmptyAndDelimiterOnlyInputGiveNothing) {
  FrameDecoder d;
  EXPECT_TRUE(decode_all(d, {}).empty());
  EXPECT_TRUE(decode_all(d, {0, 0, 0, 0}).empty());
  EXPECT_EQ(d.stats().bad_frames, 0u);
  EXPECT_EQ(d.stats().packets, 0u);
}

TEST(FrameDecoder, CleanStreamGivesEveryPacketInOrder) {
  FrameDecoder d;
  const auto packets = decode_all(d, stream(300));
  ASSERT_EQ(packets.size(), 300u);
  for (std::uint32_t n = 0; n < 300; ++n) {
    EXPECT_EQ(packets[n].sequence, n);
    expect_sample(packets[n], n);
  }
  EXPECT_EQ(d.stats().bytes_discarded, 0u);
  EXPECT_EQ(d.stats().bad_frames, 0u);
  EXPECT_EQ(d.stats().dropped_frames, 0u);
}

TEST(FrameDecoder, ByteByByteFeedingGivesTheSamePackets) {
  FrameDecoder d;
  const auto bytes = stream(20);
  std::vector<DevicePacket> packets;
  for (const auto b : bytes) {
    d.feed(std::span(&b, 1), [&](const DevicePacket& p) { packets.push_back(p); });
  }
  ASSERT_EQ(packets.size(), 20u);
  for (std::uint32_t n = 0; n < 20; ++n) expect_sample(packets[n], n);
}

TEST(FrameDecoder, EveryPacketTypeRoundTrips) {
  puppet_hello h{};
  h.protocol_version = 1;
  h.firmware_version[0] = 2;
  h.device_id = 0xDEADBEEF;
  h.pot_count = 14;
  h.rate_hz = 60;
  h.flags = PUPPET_FLAG_IMU_PRESENT;
  std::snprintf(h.name, sizeof h.name, "puppet");
  std::vector<std::uint8_t> bytes;
  append(bytes, encode_hello(5, h));
  append(bytes, encode_ack(9, PUPPET_CMD_START, PUPPET_ACK_OK));
  append(bytes, encode_command(PUPPET_CMD_SET_RATE, 3, 120));
  append(bytes, encode_command(PUPPET_CMD_IDENTIFY, 4));
  FrameDecoder d;
  const auto packets = decode_all(d, bytes);
  ASSERT_EQ(packets.size(), 4u);
  ASSERT_TRUE(packets[0].hello().has_value());
  EXPECT_EQ(packets[0].hello()->device_id, 0xDEADBEEFu);
  EXPECT_EQ(hello_name(*packets[0].hello()), "puppet");
  EXPECT_EQ(packets[0].sequence, 5);
  ASSERT_TRUE(packets[1].ack().has_value());
  EXPECT_EQ(packets[1].ack()->first, PUPPET_CMD_START);
  EXPECT_EQ(packets[1].sequence, 9);
  EXPECT_EQ(packets[2].rate_hz().value_or(0), 120);
  EXPECT_EQ(packets[3].type, PUPPET_CMD_IDENTIFY);
  EXPECT_FALSE(packets[3].sample().has_value());
}

TEST(FrameDecoder, JoiningMidFrameLosesOnlyThatFrame) {
  const auto bytes = stream(10);
  for (std::size_t cut = 1; cut < 60; ++cut) {
    FrameDecoder d;
    const auto packets = decode_all(d, std::vector<std::uint8_t>(bytes.begin() + static_cast<long>(cut), bytes.end()));
    ASSERT_GE(packets.size(), 8u) << cut;
    // Whatever is accepted is a whole, true packet.
    for (const auto& p : packets) expect_sample(p, p.sequence);
    EXPECT_EQ(d.stats().bad_frames, 0u) << "the tail before the first delimiter is not a bad frame";
  }
}

TEST(FrameDecoder, GarbageEndingInADelimiterCostsNothing) {
  std::mt19937 random(3);
  std::vector<std::uint8_t> bytes;
  for (std::uint32_t n = 0; n < 200; ++n) {
    for (int k = 0; k < static_cast<int>(random() % 40); ++k) bytes.push_back(static_cast<std::uint8_t>(random()));
    bytes.push_back(0);
    append(bytes, encode_sample(static_cast<std::uint16_t>(n), numbered_sample(n)));
  }
  FrameDecoder d;
  const auto packets = decode_all(d, bytes);
  ASSERT_EQ(packets.size(), 200u);
  for (std::uint32_t n = 0; n < 200; ++n) expect_sample(packets[n], n);
  EXPECT_GT(d.stats().bytes_discarded, 0u);
  EXPECT_EQ(d.stats().dropped_frames, 0u);
}

TEST(FrameDecoder, UnterminatedGarbageSpoilsOnlyTheNextFrame) {
  std::vector<std::uint8_t> bytes = stream(1);
  append(bytes, {'b', 'o', 'o', 't', '\r', '\n'});
  append(bytes, encode_sample(1, numbered_sample(1)));  // spoiled by the prefix
  append(bytes, encode_sample(2, numbered_sample(2)));
  FrameDecoder d;
  const auto packets = decode_all(d, bytes);
  ASSERT_EQ(packets.size(), 2u);
  expect_sample(packets[0], 0);
  expect_sample(packets[1], 2);
  EXPECT_EQ(d.stats().bad_frames, 1u);
  EXPECT_EQ(d.stats().dropped_frames, 1u);  // sequence 1 is missing
}

TEST(FrameDecoder, NoSingleByteCorruptionIsEverAccepted) {
  const auto good = encode_sample(7, numbered_sample(7));
  const auto next = encode_sample(8, numbered_sample(8));
  std::uint64_t tried = 0;
  for (std::size_t at = 0; at + 1 < good.size(); ++at) {
    for (int value = 1; value < 256; ++value) {
      if (value == good[at]) continue;
      auto bad = good;
      bad[at] = static_cast<std::uint8_t>(value);
      std::vector<std::uint8_t> bytes{0};
      append(bytes, bad);
      append(bytes, next);
      FrameDecoder d;
      const auto packets = decode_all(d, bytes);
      ASSERT_EQ(packets.size(), 1u) << "byte " << at << " = " << value;
      expect_sample(packets[0], 8);
      ++tried;
    }
  }
  EXPECT_GT(tried, 10000u);
}

TEST(FrameDecoder, RandomCorruptionNeverYieldsAFalsePacket) {
  std::mt19937 random(11);
  std::vector<std::uint8_t> bytes;
  std::vector<bool> intact;
  for (std::uint32_t n = 0; n < 3000; ++n) {
    auto frame = encode_sample(static_cast<std::uint16_t>(n), numbered_sample(n));
    const bool hit = random() % 3 == 0;
    if (hit) {  // up to 4 random bytes changed, zeros included
      for (int k = 0; k < 1 + static_cast<int>(random() % 4); ++k) {
        frame[random() % (frame.size() - 1)] ^= static_cast<std::uint8_t>(1 + random() % 255);
      }
    }
    intact.push_back(!hit);
    append(bytes, frame);
  }
  FrameDecoder d;
  const auto packets = decode_all(d, bytes);
  std::size_t intact_count = 0;
  for (bool b : intact) intact_count += b ? 1 : 0;
  for (const auto& p : packets) {
    ASSERT_LT(p.sequence, intact.size());
    expect_sample(p, p.sequence);
  }
  // A corrupted frame that made a zero can spoil its neighbour, so a few intact ones are lost.
  EXPECT_GE(packets.size(), intact_count * 95 / 100);
  EXPECT_LE(packets.size(), intact_count);
  EXPECT_GT(d.stats().bad_frames, 900u);
}

TEST(FrameDecoder, OverlongFramesAreDroppedWithoutOverflow) {
  std::vector<std::uint8_t> bytes(5000, 0x41);
  bytes.push_back(0);
  append(bytes, stream(3));
  FrameDecoder d;
  const auto packets = decode_all(d, bytes);
  EXPECT_EQ(packets.size(), 3u);
}

TEST(FrameDecoder, TruncatedAndPaddedPacketsAreRejected) {
  // A valid CRC over the wrong length for the type is still refused.
  std::array<std::uint8_t, PUPPET_MAX_PACKET> packet{};
  puppet_put_header(packet.data(), PUPPET_SAMPLE, 1);
  std::vector<std::uint8_t> frame(PUPPET_MAX_FRAME);
  frame.resize(puppet_frame_packet(packet.data(), PUPPET_SAMPLE_BODY - 1, frame.data()));
  std::vector<std::uint8_t> bytes{0};
  append(bytes, frame);
  puppet_put_header(packet.data(), 0x7E, 1);  // unknown type
  frame.resize(PUPPET_MAX_FRAME);
  frame.resize(puppet_frame_packet(packet.data(), 0, frame.data()));
  append(bytes, frame);
  FrameDecoder d;
  EXPECT_TRUE(decode_all(d, bytes).empty());
  EXPECT_EQ(d.stats().bad_frames, 2u);
}

TEST(FrameDecoder, SequenceGapsCountDroppedFramesAcrossTheWrap) {
  std::vector<std::uint8_t> bytes;
  for (const int seq : {65530, 65531, 65534, 65535, 0, 3, 4}) {
    append(bytes, encode_sample(static_cast<std::uint16_t>(seq), numbered_sample(static_cast<std::uint32_t>(seq))));
  }
  FrameDecoder d;
  EXPECT_EQ(decode_all(d, bytes).size(), 7u);
  EXPECT_EQ(d.stats().dropped_frames, 2u + 2u);
}

TEST(FrameDecoder, AHelloRestartsTheCountAndResetForgetsIt) {
  puppet_hello h{};
  std::vector<std::uint8_t> bytes = stream(5, 100);  // 100..104
  append(bytes, encode_hello(0, h));                 // the device was reset
  append(bytes, stream(3, 1));                       // 1..3
  FrameDecoder d;
  EXPECT_EQ(decode_all(d, bytes).size(), 9u);
  EXPECT_EQ(d.stats().dropped_frames, 0u);
  d.reset();
  EXPECT_EQ(decode_all(d, stream(2, 500)).size(), 2u);
  EXPECT_EQ(d.stats().dropped_frames, 0u);
}

}  // namespace
}  // namespace ps
