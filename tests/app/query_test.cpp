// Queries end to end on real data: by example and by a puppet take made from a
// behaviour, through the library and through the command line's JSON contract.
#include <gtest/gtest.h>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "app/import.hpp"
#include "app/query.hpp"
#include "cli/run_cli.hpp"
#include "io/motion_file.hpp"
#include "puppet/retarget.hpp"
#include "puppet/take_file.hpp"
#include "retrieval/settings.hpp"
#include "behaviour_take.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

class QueryTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("ps_query_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    ImportSettings settings;
    settings.inputs = {test::cmu("asf-amc/14"), test::cmu("asf-amc/13"), test::cmu("asf-amc/02")};
    settings.db = dir_ / "index.db";
    settings.descriptions = test::cmu("index.tsv");
    const auto report = run_import(settings, nullptr);
    ASSERT_TRUE(report) << report.error().describe();
    ASSERT_EQ(report->failed, 0);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  static LoadedIndex load() {
    auto index = Index::open(dir_ / "index.db", false);
    EXPECT_TRUE(index);
    auto loaded = load_index(*index, RetrievalSettings{});
    EXPECT_TRUE(loaded) << loaded.error().describe();
    return std::move(*loaded);
  }

  static inline std::filesystem::path dir_;
};

TEST_F(QueryTest, EveryBehaviourQueriedByExampleRanksItselfFirst) {
  const LoadedIndex index = load();
  int checked = 0;
  for (std::size_t i = 0; i < index.behaviors.size(); i += 3) {
    const auto& b = index.behaviors[i];
    const auto features = example_features(index, b.clip, std::pair{b.start_frame, b.end_frame});
    ASSERT_TRUE(features) << features.error().describe();
    for (const auto method : metric_names()) {
      if (method.find("gplvm") != std::string_view::npos) continue;
      for (const bool jvh : {false, true}) {
        QuerySettings settings;
        settings.limbs = LimbChoice::all();
        settings.method = std::string(method);
        settings.jvh = jvh;
        settings.top = 3;
        const auto hits = run_query(index, *features, settings);
        ASSERT_TRUE(hits) << hits.error().describe();
        ASSERT_FALSE(hits->empty());
        EXPECT_EQ(hits->front().behavior.id, b.id) << method << (jvh ? "+jvh" : "") << " " << b.clip
                                                    << " " << b.start_frame;
      }
    }
    ++checked;
  }
  EXPECT_GE(checked, 5);
}

TEST_F(QueryTest, ATakeMadeFromABehaviourFindsItUnderDspm) {
  const LoadedIndex index = load();
  int found = 0;
  int tried = 0;
  for (std::size_t i = 0; i < index.behaviors.size(); i += 4) {
    const auto& b = index.behaviors[i];
    auto take = test::take_of(b);
    ASSERT_TRUE(take) << take.error().describe();
    const auto path = dir_ / ("b" + std::to_string(b.id) + ".take.csv");
    ASSERT_TRUE(write_take(*take, path));
    const auto features = take_features(index, path);
    ASSERT_TRUE(features) << features.error().describe();
    QuerySettings settings;
    settings.method = "dspm-pca";
    settings.jvh = true;
    settings.limbs = LimbChoice::all();
    settings.top = 3;
    const auto hits = run_query(index, *features, settings);
    ASSERT_TRUE(hits);
    ++tried;
    for (const auto& hit : *hits) found += hit.behavior.id == b.id ? 1 : 0;
  }
  // Retargeting onto the index's skeleton (subject 14's) loses the other subjects'
  // proportions and the wrists, neck and spine: most, not all, land in the top 3.
  EXPECT_GE(found * 10, tried * 7) << found << " of " << tried;
  std::cout << "[ takes ] " << found << " of " << tried << " in the top 3\n";
}

TEST_F(QueryTest, CommandLineJsonContractAndErrors) {
  const std::string db = (dir_ / "index.db").string();
  const CliRun run_json = run("query --db " + db + " --example " +
                              test::cmu("asf-amc/14/14_06.amc").string() + " --range 600:960 --top 4 --json");
  ASSERT_EQ(run_json.status, 0) << run_json.err;
  const auto hits = nlohmann::json::parse(run_json.out);
  ASSERT_EQ(hits.size(), 4u);
  double previous = 1e300;
  for (const auto& hit : hits) {
    for (const char* key : {"id", "score", "clip", "start_frame", "end_frame", "fps", "description"}) {
      EXPECT_TRUE(hit.contains(key)) << key;
    }
    EXPECT_LE(hit["score"].get<double>(), previous);
    previous = hit["score"].get<double>();
  }
  const CliRun table = run("query --db " + db + " --example " +
                           test::cmu("asf-amc/14/14_06.amc").string() + " --range 600:960 --method msm --no-jvh");
  EXPECT_EQ(table.status, 0) << table.err;
  EXPECT_NE(table.out.find("rank"), std::string::npos);

  // A take shorter than 0.25 s.
  ASSERT_TRUE(write_file_atomic(dir_ / "short.take.csv",
      "time_s,torso_qw,torso_qx,torso_qy,torso_qz,l_shoulder_abd,l_shoulder_flex,l_shoulder_twist,"
      "l_elbow_flex,r_shoulder_abd,r_shoulder_flex,r_shoulder_twist,r_elbow_flex,l_hip_flex,"
      "l_hip_abd,l_knee_flex,r_hip_flex,r_hip_abd,r_knee_flex\n"
      "0,1,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n0.1,1,0,0,0,10,0,0,0,0,0,0,0,0,0,0,0,0,0\n"));
  const CliRun short_take = run("query --db " + db + " --take " + (dir_ / "short.take.csv").string());
  EXPECT_EQ(short_take.status, 2);
  EXPECT_NE(short_take.err.find("0.25"), std::string::npos) << short_take.err;
  ASSERT_TRUE(write_file_atomic(dir_ / "bad.take.csv", "time_s,torso_qw\n0,1\n"));
  const CliRun bad_take = run("query --db " + db + " --take " + (dir_ / "bad.take.csv").string());
  EXPECT_EQ(bad_take.status, 3);
  EXPECT_NE(bad_take.err.find("bad.take.csv:1"), std::string::npos) << bad_take.err;
  EXPECT_EQ(run("query --db " + db + " --example x.bvh --take y.take.csv").status, 2);
  EXPECT_EQ(run("query --db " + db + " --example " + test::cmu("asf-amc/02/02_01.amc").string() +
                " --method nope").status, 2);
  // The fusion's weight: a bad one is a usage error; another one can reorder the hits.
  const std::string fused = "query --db " + db + " --example " + test::cmu("asf-amc/14/14_06.amc").string() +
                            " --range 600:960 --method fuse-dtw-msm --top 20 --json";
  const CliRun zero = run(fused + " --fusion-weight 0");
  EXPECT_EQ(zero.status, 2);
  EXPECT_NE(zero.err.find("fusion weight"), std::string::npos) << zero.err;
  const CliRun even = run(fused + " --fusion-weight 1"), light = run(fused + " --fusion-weight 0.05");
  ASSERT_EQ(even.status, 0) << even.err;
  ASSERT_EQ(light.status, 0) << light.err;
  const auto even_hits = nlohmann::json::parse(even.out), light_hits = nlohmann::json::parse(light.out);
  ASSERT_EQ(even_hits.size(), light_hits.size());
  EXPECT_EQ(even_hits[0]["id"], light_hits[0]["id"]);  // the example's own behaviour, first under both
  bool reordered = false;
  for (std::size_t h = 0; h < even_hits.size(); ++h) reordered |= even_hits[h]["id"] != light_hits[h]["id"];
  EXPECT_TRUE(reordered);
  const CliRun gplvm = run("query --db " + db + " --example " + test::cmu("asf-amc/02/02_01.amc").string() +
                           " --method dspm-gplvm");
  EXPECT_EQ(gplvm.status, 5);  // an index imported without --gplvm
  EXPECT_NE(gplvm.err.find("re-import with --gplvm"), std::string::npos) << gplvm.err;
  // An index with no behaviours says what to do.
  ASSERT_TRUE(create_index(dir_ / "empty.db", 30.0));
  const CliRun empty = run("query --db " + (dir_ / "empty.db").string() + " --example " +
                           test::cmu("asf-amc/02/02_01.amc").string());
  EXPECT_NE(empty.status, 0);
  EXPECT_NE(empty.err.find("puppetsearch import"), std::string::npos) << empty.err;
}

}  // namespace
}  // namespace ps
