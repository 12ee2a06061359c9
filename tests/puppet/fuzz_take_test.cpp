// Replays the take reader's fuzz seeds and every input fuzz_take ever crashed on
// (fuzz/seeds/take/, fuzz/regressions/take/) through the same contract as the
// libFuzzer target (fuzz/fuzz_take.hpp), without libFuzzer.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "../../fuzz/fuzz_take.hpp"
#include "core/file.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

void replay(const std::filesystem::path& file) {
  auto text = read_file(file);
  ASSERT_TRUE(text) << text.error().describe();
  for (const auto& p : fuzz::run_take(*text)) ADD_FAILURE() << file << ": " << p;
}

TEST(FuzzTake, SeedsAreValidTakesAndKeepTheContract) {
  const auto seeds = test::fuzz_inputs("seeds", "take");
  ASSERT_GE(seeds.size(), 2u);
  for (const auto& file : seeds) {
    replay(file);
    EXPECT_TRUE(read_take(file)) << file;
  }
}

TEST(FuzzTake, MalformedInputsGiveErrorsNotViolations) {
  for (const std::string& text : std::vector<std::string>{"", "time_s\n", "\xEF\xBB\xBF", "#\n#\n", "1,2,3\n", std::string(1, '\0')}) {
    EXPECT_TRUE(fuzz::run_take(text).empty()) << text;
  }
}

TEST(FuzzTake, CrashInputsNoLongerCrash) {
  for (const auto& file : test::fuzz_inputs("regressions", "take")) replay(file);
}

}  // namespace
}  // namespace ps
