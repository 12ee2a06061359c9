// The sample take of examples/ (recorded from the emulated puppet): a query with it
// finds its source clip, and it plays on the emulator.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "cli/cli_with_index.hpp"
#include "core/file.hpp"

namespace ps::test {
namespace {

// The worst rank allowed for the best behaviour of the sample's source frames.
constexpr int kSampleRankBound = 3;  // measured: 1 (examples/README.md)

// The sample take, recorded from the emulated puppet playing 14_06's jumping jacks
// (frames 40 to 448), finds them: a behaviour of 14_06 that overlaps those frames
// ranks near the top (measured: see examples/README.md).
TEST_F(CliWithIndex, TheSampleTakeFindsItsSourceClip) {
  ASSERT_TRUE(fs::exists(sample_take())) << sample_take();
  const std::string db = index_14_06();
  const CliRun r = run("query --db " + db + " --take " + sample_take().string() + " --top 10 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto hits = nlohmann::json::parse(r.out);
  ASSERT_EQ(hits.size(), 10u);
  int best = 0;
  for (const auto& hit : hits) {
    if (hit["start_frame"].get<int>() < 448 && hit["end_frame"].get<int>() > 40) {
      best = hit["rank"].get<int>();
      break;
    }
  }
  EXPECT_GE(best, 1) << r.out;
  EXPECT_LE(best, kSampleRankBound) << r.out;
  // Each hit says how good the match is in plain terms, the best more than the last,
  // and the table shows it as a percentage.
  for (const auto& hit : hits) {
    ASSERT_TRUE(hit.contains("quality")) << hit.dump();
    EXPECT_GE(hit["quality"].get<int>(), 0);
    EXPECT_LE(hit["quality"].get<int>(), 100);
    EXPECT_EQ(hit["limbs"].size(), 5u);
  }
  EXPECT_GT(hits.front()["quality"].get<int>(), hits.back()["quality"].get<int>()) << r.out;
  const CliRun table = run("query --db " + db + " --take " + sample_take().string() + " --top 3");
  ASSERT_EQ(table.status, 0) << table.err;
  EXPECT_NE(table.out.find(" match "), std::string::npos) << table.out;
  EXPECT_NE(table.out.find(fmt::format(" {}% ", hits.front()["quality"].get<int>())), std::string::npos)
      << table.out;
}

// The sample take plays on the emulated puppet: recorded back through the same
// calibration it has about as many samples as it holds.
TEST_F(CliWithIndex, TheSampleTakePlaysOnTheEmulator) {
  ASSERT_TRUE(fs::exists(sample_take())) << sample_take();
  const fs::path calib = source_dir() / "tests/device/data/calibration_v1.json";
  const fs::path link = dir_ / "puppet.tty";
  const fs::path recorded = dir_ / "back.take.csv";
  // In the background, bounded by --duration in case the test fails on the way.
  const std::string emulate = std::string(PUPPETSEARCH_CLI) + " emulate --take " + sample_take().string() +
                              " --calib " + calib.string() + " --link " + link.string() + " --lead-in 0.5" +
                              " --duration 20 >" + (dir_ / "emulate.log").string() + " 2>&1 &";
  ASSERT_EQ(std::system(emulate.c_str()), 0);
  for (int i = 0; i < 200 && !fs::exists(link); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(link)) << [&] {
    auto log = read_file(dir_ / "emulate.log");
    return log ? *log : std::string();
  }();
  const CliRun r = run("record --device " + link.string() + " --calib " + calib.string() + " -o " +
                       recorded.string() + " --auto --max-seconds 15 </dev/null");
  ASSERT_EQ(r.status, 0) << r.err;
  auto samples = [](const fs::path& path) {
    auto text = read_file(path);
    EXPECT_TRUE(text) << path;
    int count = -1;  // the header
    std::size_t at = 0;
    const std::string& t = text ? *text : std::string();
    while (at < t.size()) {
      const auto end = t.find('\n', at);
      if (t[at] != '#') ++count;
      at = end == std::string::npos ? t.size() : end + 1;
    }
    return count;
  };
  const int want = samples(sample_take());
  const int got = samples(recorded);
  EXPECT_GT(want, 120);  // 3 s at 60 Hz and more
  EXPECT_NEAR(got, want, want / 4) << r.err;
}

}  // namespace
}  // namespace ps::test
