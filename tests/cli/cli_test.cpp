// The puppetsearch program end to end: help, exit codes, info and convert on real data.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/file.hpp"
#include "cli/run_cli.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

std::string cmu(const std::string& relative) { return test::cmu(relative).string(); }

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("ps_cli_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(Cli, HelpForEverySubcommand) {
  const CliRun top = run("--help");
  EXPECT_EQ(top.status, 0);
  EXPECT_NE(top.out.find("info"), std::string::npos);
  EXPECT_NE(top.out.find("convert"), std::string::npos);
  for (const char* command : {"info", "convert"}) {
    const CliRun help = run(std::string(command) + " --help");
    EXPECT_EQ(help.status, 0) << command;
    EXPECT_NE(help.out.find("--"), std::string::npos) << command;
  }
  EXPECT_NE(run("convert --help").out.find("--range"), std::string::npos);
}

TEST_F(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(run("").status, 2);
  EXPECT_EQ(run("frobnicate").status, 2);
  EXPECT_EQ(run("info").status, 2);
  EXPECT_EQ(run("info --no-such-flag x.bvh").status, 2);
  const CliRun not_bvh = run("convert " + cmu("asf-amc/02/02_01.amc") + " " + (dir_ / "out.txt").string());
  EXPECT_EQ(not_bvh.status, 2);
  EXPECT_NE(not_bvh.err.find(".bvh"), std::string::npos);
  const CliRun bad_range =
      run("convert " + cmu("asf-amc/02/02_01.amc") + " " + (dir_ / "o.bvh").string() + " --range 10:5");
  EXPECT_EQ(bad_range.status, 2);
  EXPECT_NE(bad_range.err.find("10:5"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "o.bvh"));
}

TEST_F(Cli, BadInputAndMissingFilesHaveTheirOwnExitCodes) {
  const CliRun missing = run("info " + (dir_ / "missing.bvh").string());
  EXPECT_EQ(missing.status, 4);
  EXPECT_NE(missing.err.find("missing.bvh"), std::string::npos);
  ASSERT_TRUE(write_file_atomic(dir_ / "bad.bvh", "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 zero\n"));
  const CliRun bad = run("info " + (dir_ / "bad.bvh").string());
  EXPECT_EQ(bad.status, 3);
  EXPECT_NE(bad.err.find("bad.bvh:4"), std::string::npos) << bad.err;
  const CliRun unknown = run("info " + (dir_ / "clip.fbx").string());
  EXPECT_NE(unknown.status, 0);
}

TEST_F(Cli, InfoJsonOnRealFiles) {
  const CliRun one = run("info --json " + cmu("asf-amc/14/14_06.amc"));
  ASSERT_EQ(one.status, 0) << one.err;
  const auto info = nlohmann::json::parse(one.out);
  ASSERT_TRUE(info.is_object());
  EXPECT_EQ(info["format"], "asf/amc");
  EXPECT_EQ(info["frames"], 5357);  // trials.tsv
  EXPECT_DOUBLE_EQ(info["fps"].get<double>(), 120.0);
  EXPECT_NEAR(info["duration_s"].get<double>(), 5357 / 120.0, 1e-9);
  EXPECT_GT(info["joints"].size(), 30u);
  EXPECT_EQ(info["feature_joints"]["left_hand"], "lwrist");
  EXPECT_NE(info["path"].get<std::string>().find("14_06.amc"), std::string::npos);

  const CliRun two = run("info --json " + cmu("asf-amc/14/14_06.amc") + " " + cmu("bvh-daz/13/13_11.bvh"));
  ASSERT_EQ(two.status, 0) << two.err;
  const auto both = nlohmann::json::parse(two.out);
  ASSERT_TRUE(both.is_array());
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(both[1]["format"], "bvh");
  EXPECT_EQ(both[1]["frames"], 416);
  EXPECT_EQ(both[1]["feature_joints"]["root"], "hip");

  const CliRun human = run("info " + cmu("bvh-daz/13/13_11.bvh"));
  EXPECT_EQ(human.status, 0);
  EXPECT_NE(human.out.find("416"), std::string::npos);
  EXPECT_NE(human.out.find("name 'lHand' (left hand)"), std::string::npos) << human.out;
}

TEST_F(Cli, RelativePathsResolveAgainstTheDataFolder) {
  const CliRun relative = run("--data " + test::data_dir().string() + " info --json cmu/asf-amc/02/02_01.amc");
  ASSERT_EQ(relative.status, 0) << relative.err;
  EXPECT_EQ(nlohmann::json::parse(relative.out)["frames"], 343);
}

TEST_F(Cli, ConvertRangeAndRate) {
  const auto out = (dir_ / "cut.bvh").string();
  const CliRun convert = run("convert " + cmu("asf-amc/02/02_01.amc") + " " + out + " --range 10:130 --fps 30");
  ASSERT_EQ(convert.status, 0) << convert.err;
  const CliRun info = run("info --json " + out);
  ASSERT_EQ(info.status, 0) << info.err;
  const auto json = nlohmann::json::parse(info.out);
  EXPECT_EQ(json["frames"], 30);  // 120 source frames span 119/120 s -> 30 frames at 30 Hz
  EXPECT_NEAR(json["fps"].get<double>(), 30.0, 1e-3);
  EXPECT_EQ(json["feature_joints"]["left_hand"], "lwrist");
}

}  // namespace
}  // namespace ps
