// Replays the fuzz seeds and every input the fuzzers ever crashed on
// (fuzz/seeds/<target>/, fuzz/regressions/<target>/) through the same code as the
// libFuzzer targets (fuzz/fuzz_inputs.hpp), without libFuzzer: under the dev build's
// sanitizers a crash fails the test, and any contract violation is reported.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "../../fuzz/fuzz_inputs.hpp"
#include "core/file.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

fuzz::Problems run(const std::string& target, std::string_view text) {
  if (target == "bvh") return fuzz::run_bvh(text);
  if (target == "asf") return fuzz::run_asf(text);
  if (target == "assimp") return fuzz::run_assimp(text);
  return fuzz::run_amc(text);
}

std::string join(const fuzz::Problems& problems) {
  std::string out;
  for (const auto& p : problems) out += p + "\n";
  return out;
}

const char* const kTargets[] = {"bvh", "asf", "amc", "assimp"};

// --- invalid inputs: errors, never violations --------------------------------------

TEST(FuzzInputs, MalformedInputsGiveErrorsWithMessageAndFile) {
  const std::string inputs[] = {
      "", std::string(1, '\0'), "\r\r\r", "HIERARCHY\nROOT", ":bonedata\nbegin\n", "1\nroot 1 2 3 4 5",
      "1\nroot nan 0 0 0 0 0", "9999999999999999999999\n", std::string(1000, '{'),
  };
  for (const char* target : kTargets) {
    for (const std::string& text : inputs) {
      SCOPED_TRACE(std::string(target) + " input: " + text.substr(0, 40));
      EXPECT_EQ(join(run(target, text)), "");
    }
  }
  auto bvh = parse_bvh("HIERARCHY\nROOT", "x.bvh");
  ASSERT_FALSE(bvh);
  EXPECT_EQ(bvh.error().file, "x.bvh");
}

TEST(FuzzInputs, CheckErrorFlagsErrorsWithoutMessageOrFile) {
  fuzz::Problems problems;
  fuzz::check_error(Error{ErrorKind::bad_input, "bad", "f.bvh", 1, 0}, "stage", problems);
  EXPECT_TRUE(problems.empty());
  fuzz::check_error(Error{ErrorKind::bad_input, "", "f.bvh", 1, 0}, "stage", problems);
  fuzz::check_error(Error{ErrorKind::bad_input, "bad", "", 1, 0}, "stage", problems);
  ASSERT_EQ(problems.size(), 2U);
  EXPECT_NE(problems[0].find("empty message"), std::string::npos);
  EXPECT_NE(problems[1].find("without a file name"), std::string::npos);
}

// --- properties of the fuzz harness itself -----------------------------------------

TEST(FuzzInputs, EmbeddedSkeletonHasCmuBones) {
  const AsfSkeleton& asf = fuzz::fuzz_asf();
  EXPECT_EQ(asf.bones.size(), 30U);
  for (const char* name : {"lfemur", "rthumb", "head", "lhipjoint"}) {
    EXPECT_GE(asf.find_bone(name), 0) << name;
  }
  EXPECT_EQ(join(fuzz::run_asf(fuzz::fuzz_asf_text())), "");
}

// Seeds are valid files on purpose: each must parse and survive the whole pipeline.
TEST(FuzzInputs, SeedsParseAndPassThePipeline) {
  for (const char* target : kTargets) {
    const auto files = test::fuzz_inputs("seeds", target);
    EXPECT_GE(files.size(), 2U) << "seeds for " << target;
    for (const auto& file : files) {
      SCOPED_TRACE(file.string());
      auto text = read_file(file);
      ASSERT_TRUE(text) << text.error().describe();
      EXPECT_EQ(join(run(target, *text)), "");
      const std::string t = target;
      if (t == "bvh") {
        auto clip = parse_bvh(*text, file.string());
        EXPECT_TRUE(clip) << clip.error().describe();
      } else if (t == "assimp") {
        const auto [name, bytes] = fuzz::assimp_input(*text);
        auto clip = parse_assimp(bytes, name);
        EXPECT_TRUE(clip) << clip.error().describe();
      } else if (t == "asf") {
        auto asf = parse_asf(*text, file.string());
        EXPECT_TRUE(asf) << asf.error().describe();
      } else {
        auto motion = parse_amc(*text, file.string(), fuzz::fuzz_asf());
        EXPECT_TRUE(motion) << motion.error().describe();
      }
    }
  }
}

// --- everything the fuzzers found ----------------------------------------------------

TEST(FuzzRegressions, CrashInputsNoLongerCrash) {
  int replayed = 0;
  for (const char* target : kTargets) {
    for (const auto& file : test::fuzz_inputs("regressions", target)) {
      SCOPED_TRACE(file.string());
      auto text = read_file(file);
      ASSERT_TRUE(text) << text.error().describe();
      EXPECT_EQ(join(run(target, *text)), "");
      ++replayed;
    }
  }
  std::cout << "replayed " << replayed << " regression inputs\n";
}

}  // namespace
}  // namespace ps
