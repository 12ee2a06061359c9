// Read-only commands work on an index nobody may write: opened immutable (no locks,
// no -shm or -wal created) where its folder cannot be written, and refusing writes.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>

#include "app/query.hpp"
#include "core/file.hpp"
#include "small_index.hpp"

namespace ps {
namespace {

using test::SmallIndex;
namespace fs = std::filesystem;

// `run` with a command in front of the program (setpriv as root).
CliRun run_as(const std::string& prefix, const std::string& args) {
  if (prefix.empty()) return run(args);
  const auto out = fs::temp_directory_path() / ("ps_ro_out_" + std::to_string(::getpid()));
  const auto err = fs::temp_directory_path() / ("ps_ro_err_" + std::to_string(::getpid()));
  const int raw = std::system((prefix + PUPPETSEARCH_CLI + " " + args + " >" + out.string() + " 2>" + err.string()).c_str());
  CliRun result;
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  result.out = test::text_of(out);
  result.err = test::text_of(err);
  fs::remove(out);
  fs::remove(err);
  return result;
}

bool exists_with(const fs::path& db, const char* suffix) { return fs::exists(db.string() + suffix); }

TEST_F(SmallIndex, ImmutableOpeningReadsAndWritesNothing) {
  const auto db = build();
  ASSERT_FALSE(exists_with(db, "-wal"));
  ASSERT_FALSE(exists_with(db, "-shm"));
  auto index = Index::open_immutable(db);
  ASSERT_TRUE(index) << index.error().describe();
  const auto loaded = load_index(*index, RetrievalSettings{});
  ASSERT_TRUE(loaded) << loaded.error().describe();
  EXPECT_EQ(static_cast<int>(loaded->behaviors.size()), behaviors_);
  EXPECT_FALSE(exists_with(db, "-wal"));
  EXPECT_FALSE(exists_with(db, "-shm"));
  const auto write = index->database().exec("CREATE TABLE scribble(a)");
  ASSERT_FALSE(write);
  EXPECT_EQ(write.error().kind, ErrorKind::io);
  EXPECT_NE(write.error().message.find("readonly"), std::string::npos) << write.error().message;
}

// The commands as a user who may not write the folder or the file (as root, run as
// nobody, so the permissions hold).
TEST_F(SmallIndex, ReadOnlyFolderStillServesReads) {
  std::string prefix;
  if (::geteuid() == 0) {
    if (!fs::exists("/usr/bin/setpriv")) GTEST_SKIP() << "root without setpriv: permissions are not enforced";
    prefix = "/usr/bin/setpriv --reuid=65534 --regid=65534 --clear-groups ";
  }
  const auto folder = dir_ / "shelf";
  fs::create_directories(folder);
  const auto db = build(folder / "index.db");
  fs::permissions(dir_, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                            fs::perms::others_read | fs::perms::others_exec);
  fs::permissions(db, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  fs::permissions(folder, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                              fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  const CliRun listed = run_as(prefix, "behaviors --db " + db.string());
  EXPECT_EQ(listed.status, 0) << listed.err;
  EXPECT_NE(listed.out.find("02_01"), std::string::npos) << listed.out;
  const CliRun query = run_as(prefix, "query --db " + db.string() + " --example " + test::example_clip());
  EXPECT_EQ(query.status, 0) << query.err;
  const CliRun stats = run_as(prefix, "stats --db " + db.string());
  EXPECT_EQ(stats.status, 0) << stats.err;
  EXPECT_FALSE(exists_with(db, "-wal"));
  EXPECT_FALSE(exists_with(db, "-shm"));
  // An import there fails as an I/O error, not a crash.
  const CliRun import = run_as(prefix, "import -q --db " + db.string() + " " + test::cmu("asf-amc/02").string());
  EXPECT_EQ(import.status, 4) << import.err;
}

}  // namespace
}  // namespace ps
