// What one fuzz input goes through for the wire decoder, shared by the libFuzzer
// target (fuzz/fuzz_frames.cpp) and the regression test
// (tests/device/fuzz_frames_test.cpp). The bytes are fed to a FrameDecoder whole and
// again in chunks whose sizes come from the input itself; the contract:
//   - both ways give the same packets (chunking must not matter);
//   - every packet has a known type, the body length of its type, and re-encodes to
//     a frame that decodes to the same packet;
//   - no more packets than 0x00 delimiters, and the byte count is exact.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "device/frame_decoder.hpp"

namespace ps::fuzz {

inline std::vector<std::string> run_frames(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> problems;
  std::vector<DevicePacket> whole, chunked;
  FrameDecoder a, b;
  a.feed(std::span(data, size), [&](const DevicePacket& p) { whole.push_back(p); });
  for (std::size_t at = 0; at < size;) {
    const std::size_t n = std::min<std::size_t>(size - at, 1 + data[at] % 61);
    b.feed(std::span(data + at, n), [&](const DevicePacket& p) { chunked.push_back(p); });
    at += n;
  }
  std::size_t delimiters = 0;
  for (std::size_t i = 0; i < size; ++i) delimiters += data[i] == 0 ? 1 : 0;
  if (a.stats().bytes != size) problems.push_back("byte count differs from the input's size");
  if (whole.size() > delimiters) problems.push_back(fmt::format("{} packets from {} delimiters", whole.size(), delimiters));
  if (whole.size() != chunked.size()) {
    problems.push_back(fmt::format("{} packets whole, {} in chunks", whole.size(), chunked.size()));
  }
  auto same = [](const DevicePacket& x, const DevicePacket& y) {
    return x.type == y.type && x.sequence == y.sequence && x.body_length == y.body_length &&
           std::equal(x.body.begin(), x.body.begin() + x.body_length, y.body.begin());
  };
  for (std::size_t i = 0; i < whole.size(); ++i) {
    const DevicePacket& p = whole[i];
    if (i < chunked.size() && !same(p, chunked[i])) problems.push_back(fmt::format("packet {} differs in chunks", i));
    if (puppet_body_length(p.type) != p.body_length) {
      problems.push_back(fmt::format("packet {} of type {} has a {}-byte body", i, p.type, p.body_length));
      continue;
    }
    std::array<std::uint8_t, PUPPET_MAX_PACKET> packet{};
    puppet_put_header(packet.data(), p.type, p.sequence);
    std::copy_n(p.body.begin(), p.body_length, packet.begin() + PUPPET_HEADER);
    std::vector<std::uint8_t> frame(PUPPET_MAX_FRAME);
    frame.resize(puppet_frame_packet(packet.data(), p.body_length, frame.data()));
    std::vector<DevicePacket> again;
    FrameDecoder c;
    c.feed(frame, [&](const DevicePacket& q) { again.push_back(q); });
    if (again.size() != 1 || !same(again[0], p)) problems.push_back(fmt::format("packet {} does not re-encode", i));
  }
  return problems;
}

}  // namespace ps::fuzz
