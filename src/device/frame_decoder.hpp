// The host's frame decoder: bytes in, sound packets out. Bytes are collected up to
// each 0x00 delimiter; a frame is accepted only when its COBS is well formed, its
// length matches its type and its CRC is right (puppet_packet_ok), so a corrupted
// frame is never accepted, and the decoder is in step again at the next 0x00.
//
// It also counts what it threw away and the device frames lost in transit, from
// gaps in the device's 16-bit sequence numbers (SAMPLE and HELLO; see packets.hpp for
// why ACKs are left out).
#pragma once

#include <cstdint>
#include <functional>
#include <span>

#include "device/packets.hpp"

namespace ps {

struct DecoderStats {
  std::uint64_t bytes = 0;            // fed in
  std::uint64_t packets = 0;          // accepted
  std::uint64_t bytes_discarded = 0;  // in frames that were dropped, and before the first 0x00
  std::uint64_t bad_frames = 0;       // frames dropped for bad COBS, length or CRC
  std::uint64_t dropped_frames = 0;   // device packets missing from sequence gaps
};

class FrameDecoder {
 public:
  using Sink = std::function<void(const DevicePacket&)>;

  // Decodes `bytes`, calling `sink` with each sound packet in order.
  void feed(std::span<const std::uint8_t> bytes, const Sink& sink);

  // Forgets the partial frame and the sequence (after a reopen); stats stay.
  void reset();

  const DecoderStats& stats() const { return stats_; }

 private:
  void end_frame(const Sink& sink);

  std::array<std::uint8_t, PUPPET_MAX_FRAME> frame_{};
  std::size_t length_ = 0;
  bool overflow_ = false;  // the current frame is longer than any packet
  bool synced_ = false;    // a 0x00 has been seen since the start or reset
  bool have_sequence_ = false;
  std::uint16_t last_sequence_ = 0;
  DecoderStats stats_;
};

}  // namespace ps
