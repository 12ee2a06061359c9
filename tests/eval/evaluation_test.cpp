// eval end to end on a real index: ranks are positions in the full ranking, results
// reproduce, the AMC/BVH copies of a trial count as hits, and the command writes its
// report files.
#include <gtest/gtest.h>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "app/import.hpp"
#include "cli/run_cli.hpp"
#include "core/file.hpp"
#include "eval/evaluation.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

class EvaluationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("ps_eval_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    ImportSettings settings;
    // Subject 13's trials; 13_11 and 13_13 are also staged as BVH.
    settings.inputs = {test::cmu("asf-amc/13"), test::cmu("bvh-daz/13/13_11.bvh"), test::cmu("bvh-daz/13/13_13.bvh")};
    settings.db = dir_ / "index.db";
    const auto report = run_import(settings, nullptr);
    ASSERT_TRUE(report) << report.error().describe();
    ASSERT_EQ(report->failed, 0);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  static inline std::filesystem::path dir_;
};

TEST_F(EvaluationTest, RanksReproduceAndTwinsCount) {
  auto index = Index::open(dir_ / "index.db", false);
  ASSERT_TRUE(index);
  auto loaded = load_index(*index, {});
  ASSERT_TRUE(loaded) << loaded.error().describe();
  EvalSettings settings;
  settings.configs = {{"dspm-pca", false, false}, {"dtw", false, false}, {"msm", true, true}};
  settings.targets = 12;
  auto a = evaluate(*loaded, settings);
  ASSERT_TRUE(a) << a.error().describe();
  EXPECT_EQ(a->targets.size(), 12u);
  EXPECT_GT(a->twins, 0);
  ASSERT_EQ(a->configs.size(), 3u);
  for (const auto& t : a->targets) {
    for (int r : t.ranks) {
      EXPECT_GE(r, 1);
      EXPECT_LE(r, a->behaviours);
    }
  }
  for (const auto& c : a->configs) {
    EXPECT_LE(c.top1, c.top5);
    EXPECT_LE(c.top5, c.top10);
    EXPECT_GE(c.mean_rank, 1.0);
    EXPECT_GT(c.median_ms, 0.0);
  }
  // Better than chance by far: a random ranking would average half the index.
  EXPECT_LT(a->configs[1].mean_rank, a->behaviours / 4.0);
  auto b = evaluate(*loaded, settings);
  ASSERT_TRUE(b);
  for (std::size_t i = 0; i < a->targets.size(); ++i) {
    EXPECT_EQ(a->targets[i].behaviour, b->targets[i].behaviour);
    EXPECT_EQ(a->targets[i].ranks, b->targets[i].ranks);
  }
  settings.seed = 2;
  auto c = evaluate(*loaded, settings);
  ASSERT_TRUE(c);
  bool differs = false;
  for (std::size_t i = 0; i < a->targets.size(); ++i) differs |= a->targets[i].behaviour != c->targets[i].behaviour;
  EXPECT_TRUE(differs);
}

TEST_F(EvaluationTest, TakesGoOntoEachSkeletonGroupUnlessOneSkeleton) {
  auto index = Index::open(dir_ / "index.db", false);
  ASSERT_TRUE(index);
  auto loaded = load_index(*index, {});
  ASSERT_TRUE(loaded) << loaded.error().describe();
  ASSERT_EQ(loaded->groups.size(), 2u);  // subject 13's ASF skeleton and the BVH one
  EvalSettings settings;
  settings.configs = {{"dtw", true, true}};
  settings.targets = 6;
  auto grouped = evaluate(*loaded, settings);
  ASSERT_TRUE(grouped) << grouped.error().describe();
  EXPECT_EQ(grouped->skeleton_groups, 2);
  settings.one_skeleton = true;
  auto one = evaluate(*loaded, settings);
  ASSERT_TRUE(one) << one.error().describe();
  EXPECT_EQ(one->skeleton_groups, 1);
  ASSERT_EQ(one->targets.size(), grouped->targets.size());
  for (std::size_t i = 0; i < one->targets.size(); ++i) {
    EXPECT_EQ(one->targets[i].behaviour, grouped->targets[i].behaviour);  // the same performances
  }
  EXPECT_NE(eval_markdown(*grouped).find("onto 2 skeleton groups"), std::string::npos);
}

TEST_F(EvaluationTest, CommandWritesMarkdownSvgAndJson) {
  const auto out = dir_ / "report";
  const CliRun eval = run("eval --db " + (dir_ / "index.db").string() +
                          " --targets 6 --methods msm,sm-pca --no-auto-limbs -o " + out.string());
  ASSERT_EQ(eval.status, 0) << eval.err;
  EXPECT_NE(eval.out.find("| msm + Jvh | all |"), std::string::npos) << eval.out;
  EXPECT_NE(eval.out.find("23.3"), std::string::npos);  // the paper's MSM mean rank beside ours
  auto svg = read_file(out / "eval.svg");
  ASSERT_TRUE(svg);
  EXPECT_EQ(svg->rfind("<svg", 0), 0u);
  EXPECT_EQ(std::count(svg->begin(), svg->end(), '\n') > 10, true);
  EXPECT_NE(svg->find("polyline"), std::string::npos);
  auto json = read_file(out / "eval.json");
  ASSERT_TRUE(json);
  const auto parsed = nlohmann::json::parse(*json);
  EXPECT_EQ(parsed["targets"].get<int>(), 6);
  EXPECT_EQ(parsed["configs"].size(), 4u);
  EXPECT_EQ(run("eval --db " + (dir_ / "index.db").string() + " --methods nope").status, 2);
  EXPECT_EQ(run("eval --db " + (dir_ / "missing.db").string()).status, 4);
}

TEST_F(EvaluationTest, EveryPuppeteerAtEveryLevel) {
  const std::string db = (dir_ / "index.db").string();
  const CliRun every = run("eval --db " + db + " --targets 4 --methods dtw --no-auto-limbs --every-puppeteer --json");
  ASSERT_EQ(every.status, 0) << every.err;
  const auto parsed = nlohmann::json::parse(every.out);
  ASSERT_EQ(parsed["runs"].size(), 5u);
  std::vector<std::string> labels;
  for (const auto& r : parsed["runs"]) {
    labels.push_back(r["puppeteer"].get<std::string>());
    EXPECT_EQ(r["targets"].get<int>(), 4);
    EXPECT_EQ(r["configs"].size(), 2u);
  }
  EXPECT_EQ(labels, (std::vector<std::string>{"angles careful", "angles novice", "effectors careful",
                                              "effectors novice", "effectors loose"}));
  // One run keeps today's JSON, with the puppeteer named.
  const CliRun one = run("eval --db " + db + " --targets 4 --methods dtw --no-auto-limbs --puppeteer effectors --json");
  ASSERT_EQ(one.status, 0) << one.err;
  const auto single = nlohmann::json::parse(one.out);
  EXPECT_EQ(single["puppeteer"].get<std::string>(), "effectors careful");
  for (int c = 0; c < 2; ++c) {  // the same performances
    EXPECT_EQ(single["configs"][c]["mean_rank"], parsed["runs"][2]["configs"][c]["mean_rank"]);
  }
  EXPECT_EQ(run("eval --db " + db + " --puppeteer angles --level loose").status, 2);
  EXPECT_EQ(run("eval --db " + db + " --puppeteer nobody").status, 2);
  EXPECT_EQ(run("eval --db " + db + " --every-puppeteer --level novice").status, 2);
}

}  // namespace
}  // namespace ps
