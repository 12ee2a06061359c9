// `kill -9` during import, at random moments, never leaves a broken or partial index;
// and a reader sees consistent data while an import writes.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <thread>

#include "index/index.hpp"
#include "index_checks.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

pid_t start_import(const std::filesystem::path& db, const std::filesystem::path& input) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl(PUPPETSEARCH_CLI, PUPPETSEARCH_CLI, "import", "--db", db.c_str(), "-q", "-j", "2",
            input.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

int rounds() {
  if (const char* env = std::getenv("PUPPETSEARCH_KILL_ROUNDS"); env != nullptr) return std::atoi(env);
  return 20;
}

class ImportKill : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("ps_kill_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(ImportKill, RandomKillsAlwaysLeaveAValidIndex) {
  const auto db = dir_ / "index.db";
  const auto input = test::cmu("asf-amc");
  // Kills are timed within the span of a whole import in this build (a release build
  // imports several times faster than the sanitizer build), so they land during it.
  const auto timing_start = std::chrono::steady_clock::now();
  {
    const pid_t whole = start_import(dir_ / "timing.db", input);
    int whole_status = 0;
    ::waitpid(whole, &whole_status, 0);
    ASSERT_TRUE(WIFEXITED(whole_status) && WEXITSTATUS(whole_status) == 0);
  }
  long whole_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                      std::chrono::steady_clock::now() - timing_start).count();
  std::mt19937 rng(2024);
  int killed_midway = 0;
  for (int round = 0; round < rounds(); ++round) {
    const bool fresh = round % 2 == 0;  // start over every other round, so kills land early as well as late
    if (fresh) {
      for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db.string() + suffix);
    }
    const pid_t child = start_import(db, input);
    ASSERT_GT(child, 0);
    const long delay_ms = std::uniform_int_distribution<long>(std::clamp<long>(whole_ms / 50, 5, 20),
                                                              std::clamp<long>(whole_ms * 9 / 10, 10, 1500))(rng);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    int status = 0;
    if (::waitpid(child, &status, WNOHANG) == 0) {
      ::kill(child, SIGKILL);
      ::waitpid(child, &status, 0);
      ++killed_midway;
    } else if (fresh) {
      // A whole import finished sooner than the timing one did (that one may have run
      // beside other tests): time the next kills by it.
      whole_ms = std::min(whole_ms, delay_ms);
    }
    if (!std::filesystem::exists(db)) continue;  // killed before the file was created
    EXPECT_EQ(test::check_index(db), "") << "round " << round;
  }
  EXPECT_GT(killed_midway, rounds() / 2) << "the kills should mostly land during the import (whole import "
                                         << whole_ms << " ms at the end)";
  // And the import then completes from whatever was left.
  const pid_t last = start_import(db, input);
  int status = 0;
  ::waitpid(last, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(test::check_index(db), "");
  auto index = Index::open(db, false);
  ASSERT_TRUE(index);
  EXPECT_EQ(index->stats()->clips, 111);
}

TEST_F(ImportKill, ReadersSeeConsistentDataDuringAnImport) {
  const auto db = dir_ / "index.db";
  const pid_t child = start_import(db, test::cmu("asf-amc"));
  ASSERT_GT(child, 0);
  int checks = 0;
  int status = 0;
  while (::waitpid(child, &status, WNOHANG) == 0) {
    if (std::filesystem::exists(db)) {
      // The file appears only once its schema is committed (created under another
      // name, then renamed), so every look at it must find a consistent index.
      EXPECT_EQ(test::check_index(db), "") << "check " << checks;
      ++checks;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_GT(checks, 0);
  EXPECT_EQ(test::check_index(db), "");
}

}  // namespace
}  // namespace ps
