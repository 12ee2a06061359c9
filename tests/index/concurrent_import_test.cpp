// Two imports into one index take turns (the import lock, index/index_lock.hpp): run
// together into a new index they leave it sound and complete every time, and an
// import started while another holds the lock says it waits, then finishes.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <thread>

#include "core/file.hpp"
#include "index/index_lock.hpp"
#include "index_checks.hpp"
#include "small_index.hpp"

namespace ps {
namespace {

using test::SmallIndex;

pid_t start_import(const std::filesystem::path& db, const std::filesystem::path& err) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) ::dup2(fd, 2);
    ::execl(PUPPETSEARCH_CLI, PUPPETSEARCH_CLI, "import", "--db", db.c_str(), "-q", "-j", "1",
            test::cmu("asf-amc/02").c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

int finish(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int behavior_count(const std::filesystem::path& db) {
  auto index = Index::open(db, false);
  if (!index) return -1;
  auto stats = index->stats();
  return stats ? stats->behaviors : -1;
}

TEST_F(SmallIndex, TwoImportsIntoANewIndexLeaveItWhole) {
  const int expected = behavior_count(build(dir_ / "single.db"));
  ASSERT_GT(expected, 0);
  const auto db = dir_ / "c.db";
  for (int round = 0; round < 4; ++round) {
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db.string() + suffix);
    const pid_t a = start_import(db, dir_ / "a.err");
    const pid_t b = start_import(db, dir_ / "b.err");
    EXPECT_EQ(finish(a), 0) << test::text_of(dir_ / "a.err");
    EXPECT_EQ(finish(b), 0) << test::text_of(dir_ / "b.err");
    EXPECT_EQ(test::check_index(db), "") << "round " << round;
    EXPECT_EQ(behavior_count(db), expected) << "round " << round;
    // The second to run found every file unchanged.
    const std::string both = test::text_of(dir_ / "a.err") + test::text_of(dir_ / "b.err");
    EXPECT_NE(both.find("3 unchanged"), std::string::npos) << both;
  }
}

TEST_F(SmallIndex, AnImportWaitsForTheLockHolder) {
  const auto db = build();
  const int expected = behavior_count(db);
  auto acquired = IndexLock::acquire(db, nullptr);
  ASSERT_TRUE(acquired) << acquired.error().describe();
  std::optional<IndexLock> lock(std::move(*acquired));
  const auto err = dir_ / "waiting.err";
  const pid_t child = start_import(db, err);
  // No time limit on being slow: wait for it to say it waits (generous ceiling).
  std::string said;
  for (int i = 0; i < 600 && said.find("waiting") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    said = test::text_of(err);
  }
  EXPECT_NE(said.find("another import of " + db.string() + " is running"), std::string::npos) << said;
  int status = 0;
  EXPECT_EQ(::waitpid(child, &status, WNOHANG), 0) << "it should wait while the lock is held";
  lock.reset();  // release
  EXPECT_EQ(finish(child), 0) << test::text_of(err);
  EXPECT_EQ(test::check_index(db), "");
  EXPECT_EQ(behavior_count(db), expected);
  EXPECT_TRUE(std::filesystem::exists(IndexLock::path_for(db)));
}

}  // namespace
}  // namespace ps
