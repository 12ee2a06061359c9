// A test folder and an index of CMU 14_06 built with the program, for the CLI tests
// of what a new user meets first (export, the sample take, messages).
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/run_cli.hpp"
#include "support/data.hpp"

namespace ps::test {

namespace fs = std::filesystem;

inline std::string cmu_path(const std::string& relative) { return cmu(relative).string(); }
inline fs::path sample_take() { return source_dir() / "examples" / "jumping-jacks.take.csv"; }

class CliWithIndex : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ps_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // An index of CMU 14_06 (jumping jacks, jog, squats, side twists, stretches).
  std::string index_14_06() {
    const std::string db = (dir_ / "index.db").string();
    const CliRun import = run("import -q --db " + db + " " + cmu_path("asf-amc/14/14_06.amc") + " --descriptions " +
                              cmu_path("index.tsv"));
    EXPECT_EQ(import.status, 0) << import.err;
    return db;
  }
  nlohmann::json behaviors(const std::string& db) {
    const CliRun listed = run("behaviors --json --db " + db);
    EXPECT_EQ(listed.status, 0) << listed.err;
    return nlohmann::json::parse(listed.out);
  }
  fs::path dir_;
};

}  // namespace ps::test
