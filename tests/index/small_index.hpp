// A test folder with a small real index (CMU subject 02's three clips, imported in
// the test) and helpers to run the program and edit copies of the index.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include "app/import.hpp"
#include "cli/run_cli.hpp"
#include "core/file.hpp"
#include "index/index.hpp"
#include "support/data.hpp"

namespace ps::test {

// A small text file's contents, "" when it cannot be read.
inline std::string text_of(const std::filesystem::path& path) {
  auto text = read_file(path);
  return text ? *text : std::string();
}

// A clip of the small index, for query --example.
inline std::string example_clip() { return cmu("asf-amc/02/02_01.amc").string(); }

class SmallIndex : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("ps_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::filesystem::permissions(dir_, std::filesystem::perms::owner_all, std::filesystem::perm_options::add);
    for (const auto& entry : std::filesystem::recursive_directory_iterator(dir_)) {
      std::error_code ec;
      std::filesystem::permissions(entry.path(), std::filesystem::perms::owner_all,
                                   std::filesystem::perm_options::add, ec);
    }
    std::filesystem::remove_all(dir_);
  }

  // Imports subject 02 into `db` (default dir_/index.db), closed and checkpointed.
  std::filesystem::path build(std::filesystem::path db = {}) {
    if (db.empty()) db = dir_ / "index.db";
    ImportSettings settings;
    settings.inputs = {cmu("asf-amc/02")};
    settings.db = db;
    settings.jobs = 2;
    auto report = run_import(settings, nullptr);
    EXPECT_TRUE(report) << (report ? "" : report.error().describe());
    if (report) behaviors_ = report->behaviors;
    return db;
  }

  // A copy of `db` edited with SQL (foreign keys off, as a hand edit would be).
  std::filesystem::path edited(const std::filesystem::path& db, const std::string& name, const std::string& sql) {
    const auto copy = dir_ / name;
    std::filesystem::copy_file(db, copy, std::filesystem::copy_options::overwrite_existing);
    auto handle = sql::Database::open(copy, sql::Database::Mode::read_write);
    EXPECT_TRUE(handle);
    EXPECT_TRUE(handle->exec(sql)) << sql;
    EXPECT_TRUE(handle->close());
    return copy;
  }

  std::filesystem::path dir_;
  int behaviors_ = 0;
};

}  // namespace ps::test
