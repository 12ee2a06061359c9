// The wire decoder's throughput: a clean stream of SAMPLE frames, and one with garbage
// bursts and corrupted frames, fed in 4 KiB reads as the session does.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "device/frame_decoder.hpp"

namespace {

std::vector<std::uint8_t> sample_stream(int frames, bool faults) {
  std::mt19937 random(1);
  std::vector<std::uint8_t> bytes;
  for (int n = 0; n < frames; ++n) {
    puppet_sample s{};
    s.time_us = static_cast<std::uint32_t>(n) * 16667u;
    for (unsigned i = 0; i < PUPPET_POT_COUNT; ++i) s.pots[i] = static_cast<std::uint16_t>(random() % 16369);
    s.quat[0] = 16384;
    auto frame = ps::encode_sample(static_cast<std::uint16_t>(n), s);
    if (faults && n % 10 == 0) frame[5] ^= 0x5A;
    if (faults && n % 10 == 5) {
      for (int k = 0; k < 8; ++k) bytes.push_back(static_cast<std::uint8_t>(random() | 1));
    }
    bytes.insert(bytes.end(), frame.begin(), frame.end());
  }
  return bytes;
}

void decode(benchmark::State& state, bool faults) {
  const auto bytes = sample_stream(10000, faults);
  std::uint64_t packets = 0;
  for (auto _ : state) {
    ps::FrameDecoder decoder;
    for (std::size_t at = 0; at < bytes.size(); at += 4096) {
      const std::size_t n = std::min<std::size_t>(4096, bytes.size() - at);
      decoder.feed(std::span(bytes.data() + at, n), [&](const ps::DevicePacket&) { ++packets; });
    }
    benchmark::DoNotOptimize(packets);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 10000);
}

void BM_DecodeCleanStream(benchmark::State& state) { decode(state, false); }
void BM_DecodeFaultyStream(benchmark::State& state) { decode(state, true); }
BENCHMARK(BM_DecodeCleanStream);
BENCHMARK(BM_DecodeFaultyStream);

}  // namespace
