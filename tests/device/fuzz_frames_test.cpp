// Replays the wire decoder's fuzz seeds and every input fuzz_frames ever crashed on
// (fuzz/seeds/frames/, fuzz/regressions/frames/) through the same contract as the
// libFuzzer target (fuzz/fuzz_frames.hpp), without libFuzzer.
#include <gtest/gtest.h>

#include <filesystem>

#include "../../fuzz/fuzz_frames.hpp"
#include "core/file.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

void replay(const std::filesystem::path& file) {
  auto bytes = read_file(file);
  ASSERT_TRUE(bytes) << bytes.error().describe();
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes->data());  // NOLINT: bytes
  for (const auto& p : fuzz::run_frames(data, bytes->size())) ADD_FAILURE() << file << ": " << p;
}

TEST(FuzzFrames, SeedsAreRealFramesAndKeepTheContract) {
  const auto seeds = test::fuzz_inputs("seeds", "frames");
  ASSERT_GE(seeds.size(), 4u);
  for (const auto& file : seeds) {
    replay(file);
    auto bytes = read_file(file);
    ASSERT_TRUE(bytes);
    FrameDecoder d;
    int packets = 0;
    d.feed(std::span(reinterpret_cast<const std::uint8_t*>(bytes->data()), bytes->size()),  // NOLINT
           [&](const DevicePacket&) { ++packets; });
    EXPECT_GE(packets, 2) << file << ": a seed should hold sound frames";
  }
}

TEST(FuzzFrames, RegressionsKeepTheContract) {
  for (const auto& file : test::fuzz_inputs("regressions", "frames")) replay(file);
}

}  // namespace
}  // namespace ps
