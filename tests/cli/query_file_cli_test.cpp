// The query file from the command line: import writes INDEX.query, query maps it and
// answers exactly as from the index's rows, and an import that changes the index
// writes it anew, so that no query finds it stale.
#include <gtest/gtest.h>

#include "cli/run_cli.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

TEST(QueryFileCli, ImportWritesItAndQueriesAnswerAsFromTheRows) {
  const auto dir = std::filesystem::temp_directory_path() / ("ps_query_file_cli_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string db = (dir / "index.db").string();
  const std::filesystem::path file = db + ".query";
  const CliRun import = run("import -q --db " + db + " " + test::cmu("asf-amc/02").string());
  ASSERT_EQ(import.status, 0) << import.err;
  ASSERT_TRUE(std::filesystem::exists(file));
  const std::string query = "query --json --top 5 --db " + db + " --example " +
                            test::cmu("asf-amc/02/02_02.amc").string() + " --range 0:240";
  const CliRun mapped = run(query);
  ASSERT_EQ(mapped.status, 0) << mapped.err;
  EXPECT_EQ(mapped.err, "");  // nothing to say: the file was used
  std::filesystem::remove(file);
  const CliRun rows = run(query);
  ASSERT_EQ(rows.status, 0) << rows.err;
  EXPECT_EQ(rows.out, mapped.out);
  EXPECT_TRUE(std::filesystem::exists(file));  // written again by that query

  // A change to the index: import rewrites the file for the new content.
  const CliRun more = run("import -q --db " + db + " " + test::cmu("asf-amc/10").string());
  ASSERT_EQ(more.status, 0) << more.err;
  const CliRun after = run(query);
  ASSERT_EQ(after.status, 0) << after.err;
  EXPECT_EQ(after.err, "");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ps
