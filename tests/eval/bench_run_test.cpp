// bench on a real index: grown sets keep the originals, rows cover every method with
// and without Jvh per thread count, the JSON contract holds.
#include <gtest/gtest.h>

#include <unistd.h>

#include <map>
#include <set>
#include <tuple>

#include <nlohmann/json.hpp>

#include "app/import.hpp"
#include "cli/run_cli.hpp"
#include "eval/bench_run.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

class BenchRunTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("ps_bench_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    ImportSettings settings;
    settings.inputs = {test::cmu("asf-amc/02"), test::cmu("asf-amc/14")};
    settings.db = dir_ / "index.db";
    const auto report = run_import(settings, nullptr);
    ASSERT_TRUE(report) << report.error().describe();
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  static inline std::filesystem::path dir_;
};

TEST_F(BenchRunTest, GrownSetKeepsTheOriginalsAndPerturbsTheCopies) {
  auto index = Index::open(dir_ / "index.db", false);
  ASSERT_TRUE(index);
  auto loaded = load_index(*index, {});
  ASSERT_TRUE(loaded);
  const ModelSet& set = *loaded->set;
  auto grown = grow_model_set(set, set.size() * 3 + 1, 7, {});
  ASSERT_TRUE(grown) << grown.error().describe();
  ASSERT_EQ(grown->size(), set.size() * 3 + 1);
  for (int b = 0; b < set.size(); ++b) EXPECT_TRUE(grown->model(b).features.isApprox(set.model(b).features));
  const auto& copy = grown->model(set.size());
  ASSERT_EQ(copy.features.rows(), set.model(0).features.rows());
  const double change = (copy.features - set.model(0).features).cwiseAbs().maxCoeff();
  EXPECT_GT(change, 1e-4);
  EXPECT_LT(change, 0.5);
  EXPECT_FALSE(grow_model_set(set, 0, 7, {}));
}

TEST_F(BenchRunTest, CommandPrintsEveryMethodJvhAndThreadCount) {
  const CliRun bench = run("bench --db " + (dir_ / "index.db").string() + " --behaviors 200 --queries 2 --threads 1,2 --json");
  ASSERT_EQ(bench.status, 0) << bench.err;
  const auto rows = nlohmann::json::parse(bench.out);
  std::set<std::tuple<std::string, bool, bool, int>> seen;
  for (const auto& row : rows) {
    for (const char* key : {"method", "jvh", "threads", "behaviors", "median_ms", "rank_median_ms", "baseline_median_ms"}) {
      ASSERT_TRUE(row.contains(key)) << key;
    }
    EXPECT_EQ(row["behaviors"].get<int>(), 200);
    EXPECT_GT(row["median_ms"].get<double>(), 0.0);
    // The ranking is part of the whole path.
    EXPECT_GT(row["rank_median_ms"].get<double>(), 0.0);
    EXPECT_LT(row["rank_median_ms"].get<double>(), row["median_ms"].get<double>());
    if (row["method"].get<std::string>().rfind("fuse-", 0) == 0) {
      EXPECT_TRUE(row["baseline_median_ms"].is_null());  // rank fusion has no plain implementation
    } else {
      EXPECT_GT(row["baseline_median_ms"].get<double>(), 0.0);
    }
    // The two-thread rows carry the paired speed-up over the one-thread rows.
    ASSERT_TRUE(row.contains("rank_speedup"));
    if (row["threads"].get<int>() == 1) {
      EXPECT_TRUE(row["rank_speedup"].is_null());
    } else {
      EXPECT_GT(row["rank_speedup"].get<double>(), 0.0);
    }
    seen.insert({row["method"].get<std::string>(), row["jvh"].get<bool>(), row["exact"].get<bool>(),
                 row["threads"].get<int>()});
  }
  for (const char* method : {"dtw", "sm-pca", "msm", "dspm-pca"}) {
    for (const bool jvh : {false, true}) {
      for (const int threads : {1, 2}) EXPECT_TRUE(seen.count({method, jvh, false, threads})) << method;
    }
  }
  EXPECT_TRUE(seen.count({"dspm-pca", false, true, 1}));
  const CliRun table = run("bench --db " + (dir_ / "index.db").string() + " --queries 1 --threads 1 --no-baseline");
  ASSERT_EQ(table.status, 0) << table.err;
  EXPECT_NE(table.out.find("Table 4: 540 ms"), std::string::npos) << table.out;
  EXPECT_EQ(table.out.find("plain arithmetic loop"), std::string::npos) << "no ceiling with one thread";
  const CliRun two = run("bench --db " + (dir_ / "index.db").string() + " --methods msm --queries 2 --no-baseline");
  ASSERT_EQ(two.status, 0) << two.err;
  EXPECT_NE(two.out.find("a plain arithmetic loop"), std::string::npos) << two.out;
  EXPECT_NE(two.out.find("(median of 4 pairs)"), std::string::npos) << two.out;
  EXPECT_EQ(run("bench --db " + (dir_ / "index.db").string() + " --threads 0 --queries 1").status, 2);
}

TEST_F(BenchRunTest, MethodsOptionTimesOnlyTheNamedMetrics) {
  const std::string db = (dir_ / "index.db").string();
  const CliRun bench = run("bench --db " + db + " --methods msm,sm-pca --queries 1 --threads 1 --no-baseline --json");
  ASSERT_EQ(bench.status, 0) << bench.err;
  std::set<std::string> methods;
  for (const auto& row : nlohmann::json::parse(bench.out)) methods.insert(row["method"].get<std::string>());
  EXPECT_EQ(methods, (std::set<std::string>{"msm", "sm-pca"}));
  const CliRun unknown = run("bench --db " + db + " --methods msm,nearest --queries 1 --threads 1 --no-baseline");
  EXPECT_NE(unknown.status, 0);
  EXPECT_NE(unknown.err.find("nearest"), std::string::npos) << unknown.err;
}

// --candidates: rows ranked through the candidate stage carry their count and the
// recall of the exhaustive top 10; keeping every behaviour recalls all of it.
TEST_F(BenchRunTest, CandidateRowsCarryTheirCountAndRecall) {
  const std::string db = (dir_ / "index.db").string();
  const CliRun bench =
      run("bench --db " + db + " --methods dtw,fuse-dtw-msm --queries 2 --threads 1 --no-baseline --candidates 100000,6 --json");
  ASSERT_EQ(bench.status, 0) << bench.err;
  std::map<std::tuple<std::string, bool, int>, double> recall;
  for (const auto& row : nlohmann::json::parse(bench.out)) {
    ASSERT_EQ(row["row"], "ranking");
    const int candidates = row["candidates"].get<int>();
    if (candidates == 0) {
      EXPECT_TRUE(row["recall"].is_null());
      continue;
    }
    ASSERT_TRUE(row["recall"].is_number()) << row.dump();
    ASSERT_TRUE(row["graph_recall"].is_number()) << row.dump();
    EXPECT_GE(row["graph_recall"].get<double>(), 0.0);
    EXPECT_LE(row["graph_recall"].get<double>(), 1.0);
    if (candidates == 100000) EXPECT_DOUBLE_EQ(row["graph_recall"].get<double>(), 1.0);
    recall[{row["method"].get<std::string>(), row["jvh"].get<bool>(), candidates}] = row["recall"].get<double>();
  }
  ASSERT_EQ(recall.size(), 8u);  // two methods, with and without Jvh, two counts
  for (const auto& [key, value] : recall) {
    if (std::get<2>(key) == 100000) {
      EXPECT_DOUBLE_EQ(value, 1.0) << std::get<0>(key);
    } else {
      EXPECT_GE(value, 0.0);
      EXPECT_LE(value, 1.0);
      // 6 candidates hold at most 6 of DTW's top 10 (the fusion's MSM ranks every behaviour).
      if (std::get<0>(key) == "dtw") EXPECT_LE(value, 0.6);
    }
  }
  const CliRun table = run("bench --db " + db + " --methods dtw --queries 1 --threads 1 --no-baseline --candidates 6");
  ASSERT_EQ(table.status, 0) << table.err;
  EXPECT_NE(table.out.find("dtw of 6 (recall"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("Candidate stage"), std::string::npos);
}

TEST_F(BenchRunTest, StartupTimesBothLoadsAndTheGrownSetsQueryFile) {
  const CliRun bench = run("bench --db " + (dir_ / "index.db").string() +
                           " --startup --behaviors 300 --methods msm --queries 1 --threads 1 --no-baseline");
  ASSERT_EQ(bench.status, 0) << bench.err;
  EXPECT_NE(bench.out.find("from its rows"), std::string::npos) << bench.out;
  EXPECT_NE(bench.out.find("from the query file"), std::string::npos) << bench.out;  // bench's own load wrote it
  EXPECT_NE(bench.out.find("| msm | cold | 300 |"), std::string::npos) << bench.out;
  EXPECT_NE(bench.out.find("| msm | cached | 300 |"), std::string::npos) << bench.out;

  // The same rows in --json, beside the ranking rows.
  const CliRun json = run("bench --db " + (dir_ / "index.db").string() +
                          " --startup --behaviors 300 --methods msm --queries 1 --threads 1 --no-baseline --json");
  ASSERT_EQ(json.status, 0) << json.err;
  std::map<std::string, int> kinds;
  std::set<std::string> loads, pages;
  for (const auto& row : nlohmann::json::parse(json.out)) {
    const std::string kind = row.at("row").get<std::string>();
    ++kinds[kind];
    if (kind == "load") {
      loads.insert(row.at("from").get<std::string>());
      EXPECT_GT(row.at("ms").get<double>(), 0.0);
      EXPECT_GT(row.at("behaviors").get<int>(), 0);
    } else if (kind == "open") {
      pages.insert(row.at("pages").get<std::string>());
      EXPECT_EQ(row.at("method").get<std::string>(), "msm");
      EXPECT_EQ(row.at("behaviors").get<int>(), 300);
      EXPECT_GT(row.at("file_mb").get<double>(), 0.0);
      EXPECT_GT(row.at("first_query_ms").get<double>(), 0.0);
      EXPECT_DOUBLE_EQ(row.at("open_plus_first_ms").get<double>(),
                       row.at("open_ms").get<double>() + row.at("first_query_ms").get<double>());
      EXPECT_TRUE(row.at("resident_mb").contains("warm"));
    }
  }
  EXPECT_EQ(kinds["ranking"], 2);  // msm, with and without Jvh
  EXPECT_EQ(loads, (std::set<std::string>{"rows", "query_file"}));
  EXPECT_EQ(pages, (std::set<std::string>{"cold", "cached"}));
}

}  // namespace
}  // namespace ps
