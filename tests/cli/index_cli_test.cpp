// import, behaviors and stats from the command line: the JSON contract outside tools
// read, exit statuses, and clear errors for files that are not an index.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli/run_cli.hpp"
#include "core/file.hpp"
#include "support/scratch_dir.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

class IndexCli : public ::testing::Test {
 protected:
  void SetUp() override {
    db_ = (dir_ / "index.db").string();
  }
  test::ScratchDir scratch_{"index_cli"};
  const std::filesystem::path dir_ = scratch_.path();
  std::string db_;
};

TEST_F(IndexCli, ImportThenListAsJson) {
  const CliRun import = run("import --db " + db_ + " " + test::cmu("asf-amc/02").string() + " " +
                            test::cmu("asf-amc/10").string() + " --descriptions " +
                            test::cmu("index.tsv").string() + " -j 2");
  ASSERT_EQ(import.status, 0) << import.err;
  EXPECT_NE(import.err.find("6 imported"), std::string::npos) << import.err;  // not a terminal: log lines
  EXPECT_NE(import.err.find("[6/6]"), std::string::npos);

  const CliRun listed = run("behaviors --json --db " + db_);
  ASSERT_EQ(listed.status, 0) << listed.err;
  const auto behaviors = nlohmann::json::parse(listed.out);
  ASSERT_TRUE(behaviors.is_array());
  ASSERT_GE(behaviors.size(), 6u);
  for (const auto& b : behaviors) {
    EXPECT_TRUE(b["id"].is_number_integer());
    EXPECT_TRUE(std::filesystem::path(b["clip"].get<std::string>()).is_absolute());
    EXPECT_LT(b["start_frame"].get<int>(), b["end_frame"].get<int>());
    EXPECT_DOUBLE_EQ(b["fps"].get<double>(), 120.0);
    EXPECT_NEAR(b["duration_s"].get<double>(),
                (b["end_frame"].get<int>() - b["start_frame"].get<int>()) / 120.0, 1e-9);
    EXPECT_TRUE(b["description"].is_string());
  }
  EXPECT_EQ(behaviors[0]["description"], "walk");

  const CliRun again = run("import --db " + db_ + " " + test::cmu("asf-amc/02").string());
  ASSERT_EQ(again.status, 0);
  EXPECT_NE(again.err.find("3 unchanged"), std::string::npos) << again.err;
  EXPECT_EQ(nlohmann::json::parse(run("behaviors --json --db " + db_).out), behaviors);

  const CliRun stats = run("stats --json --db " + db_);
  ASSERT_EQ(stats.status, 0);
  const auto s = nlohmann::json::parse(stats.out);
  EXPECT_EQ(s["clips"], 6);
  EXPECT_EQ(s["behaviors"].get<std::size_t>(), behaviors.size());
  EXPECT_GT(s["hours"].get<double>(), 0.0);
  EXPECT_NE(run("stats --db " + db_).out.find("behaviours"), std::string::npos);
}

TEST_F(IndexCli, FailedFilesMakeTheExitStatusNonZero) {
  const auto source = dir_ / "in";
  std::filesystem::create_directories(source);
  std::filesystem::copy_file(test::cmu("bvh-daz/03/03_01.bvh"), source / "03_01.bvh");
  ASSERT_TRUE(write_file_atomic(source / "bad.bvh", "HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 x\n}\n"));
  const CliRun import = run("import --db " + db_ + " " + source.string());
  EXPECT_EQ(import.status, 3);
  EXPECT_NE(import.err.find("bad.bvh:4"), std::string::npos) << import.err;
  EXPECT_NE(import.err.find("1 imported"), std::string::npos);
  EXPECT_NE(import.err.find("1 failed"), std::string::npos);
}

TEST_F(IndexCli, NotAnIndexGetsAClearError) {
  ASSERT_TRUE(write_file_atomic(dir_ / "notes.txt", "shopping list\n"));
  const CliRun listed = run("behaviors --db " + (dir_ / "notes.txt").string());
  EXPECT_EQ(listed.status, 3);
  EXPECT_NE(listed.err.find("not an index"), std::string::npos) << listed.err;
  const CliRun missing = run("stats --db " + (dir_ / "none.db").string());
  EXPECT_EQ(missing.status, 4);
  EXPECT_NE(missing.err.find("puppetsearch import"), std::string::npos) << missing.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "none.db"));
  const CliRun no_input = run("import --db " + db_ + " " + (dir_ / "nowhere").string());
  EXPECT_EQ(no_input.status, 4);
  EXPECT_EQ(run("import --help").status, 0);
  EXPECT_NE(run("import --help").out.find("--rebuild"), std::string::npos);
}

}  // namespace
}  // namespace ps
