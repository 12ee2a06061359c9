// Replays the description reader's fuzz seeds and every input fuzz_descriptions ever crashed on
// (fuzz/seeds/descriptions/, fuzz/regressions/descriptions/) through the same contract as the
// libFuzzer target (fuzz/fuzz_descriptions.hpp), without libFuzzer.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "../../fuzz/fuzz_descriptions.hpp"
#include "core/file.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

void replay(const std::filesystem::path& file) {
  auto text = read_file(file);
  ASSERT_TRUE(text) << text.error().describe();
  for (const auto& p : fuzz::run_descriptions(*text)) ADD_FAILURE() << file << ": " << p;
}

TEST(FuzzDescriptions, SeedsAreValidDescriptionFilesAndKeepTheContract) {
  const auto seeds = test::fuzz_inputs("seeds", "descriptions");
  ASSERT_GE(seeds.size(), 2u);
  for (const auto& file : seeds) {
    replay(file);
    EXPECT_TRUE(read_descriptions(file)) << file;
  }
}

TEST(FuzzDescriptions, MalformedInputsGiveErrorsNotViolations) {
  for (const std::string& text : std::vector<std::string>{"", "trial\n", "\xEF\xBB\xBF", "\t\n", "a\t\xFF\n", std::string(1, '\0')}) {
    EXPECT_TRUE(fuzz::run_descriptions(text).empty()) << text;
  }
}

TEST(FuzzDescriptions, CrashInputsNoLongerCrash) {
  for (const auto& file : test::fuzz_inputs("regressions", "descriptions")) replay(file);
}

}  // namespace
}  // namespace ps
