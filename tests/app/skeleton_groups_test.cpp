// Skeleton groups on real data: the staged skeletons' proportions, an index of AMC and
// BVH trials split into CMU groups and a BVH group, puppet takes ranked per group (a
// take made from a BVH behaviour finds it), and a one-skeleton index ranked exactly as
// without groups.
#include <algorithm>
#include <gtest/gtest.h>

#include <unistd.h>

#include <iostream>
#include <set>
#include <map>

#include <nlohmann/json.hpp>

#include "app/import.hpp"
#include "app/query.hpp"
#include "cli/run_cli.hpp"
#include "io/motion_file.hpp"
#include "puppet/retarget.hpp"
#include "puppet/take_file.hpp"
#include "retrieval/metric.hpp"
#include "behaviour_take.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

Eigen::VectorXf tpose_of(const std::string& file) {
  auto clip = read_motion(test::cmu(file));
  EXPECT_TRUE(clip) << clip.error().describe();
  auto query = QuerySkeleton::create(StoredSkeleton{clip->skeleton, {}, {}});
  EXPECT_TRUE(query) << query.error().describe();
  return tpose_features(**query);
}

TEST(SkeletonProportions, CmuSubjectsAreNearerEachOtherThanTheBvhConversions) {
  const auto bvh = tpose_of("bvh-daz/13/13_11.bvh");
  // Every cgspeed conversion has the same skeleton.
  EXPECT_LT(proportion_difference_m(bvh, tpose_of("bvh-daz/07/07_05.bvh")), 1e-4);
  // One trial of every staged subject (its ASF skeleton).
  std::vector<std::pair<std::string, Eigen::VectorXf>> subjects;
  for (const auto& asf : test::data_files(".asf")) {
    for (const auto& entry : std::filesystem::directory_iterator(asf.parent_path())) {
      if (entry.path().extension() != ".amc") continue;
      subjects.emplace_back(asf.stem().string(), tpose_of("asf-amc/" + asf.stem().string() + "/" +
                                                          entry.path().filename().string()));
      break;
    }
  }
  ASSERT_GE(subjects.size(), 10u);
  double cmu_largest = 0, bvh_smallest = 1e9;
  for (const auto& [name, a] : subjects) {
    std::string row;
    for (const auto& [other, b] : subjects) {
      const double d = proportion_difference_m(a, b);
      if (name != other) {
        EXPECT_GT(d, 0.0);  // the subjects' skeletons do differ
      }
      cmu_largest = std::max(cmu_largest, d);
      row += fmt::format(" {:4.1f}", 100 * d);
    }
    const double from_bvh = proportion_difference_m(a, bvh);
    bvh_smallest = std::min(bvh_smallest, from_bvh);
    std::cout << "[ tpose cm ] " << name << ":" << row << " | bvh " << fmt::format("{:4.1f}", 100 * from_bvh) << "\n";
  }
  // The subjects spread over up to 11 cm, the BVH skeleton 17 cm or more from each.
  EXPECT_GT(bvh_smallest, 2 * kSkeletonGroupTolerance_m);
  EXPECT_LT(cmu_largest + 0.05, bvh_smallest);
}

class SkeletonGroupsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("ps_groups_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    // Subjects 2 and 13's ASF/AMC trials and BVH trials of subjects 12 and 13 (five of
    // subject 13's staged both ways).
    ImportSettings settings;
    settings.inputs = {test::cmu("asf-amc/02"), test::cmu("asf-amc/13"), test::cmu("bvh-daz/12"),
                       test::cmu("bvh-daz/13")};
    settings.db = dir_ / "both.db";
    auto report = run_import(settings, nullptr);
    ASSERT_TRUE(report) << report.error().describe();
    ASSERT_EQ(report->failed, 0);
    ImportSettings one;
    one.inputs = {test::cmu("asf-amc/14")};
    one.db = dir_ / "one.db";
    report = run_import(one, nullptr);
    ASSERT_TRUE(report) << report.error().describe();
    ASSERT_EQ(report->failed, 0);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  static LoadedIndex load(const std::string& name) {
    auto index = Index::open(dir_ / name, false);
    EXPECT_TRUE(index);
    auto loaded = load_index(*index, RetrievalSettings{});
    EXPECT_TRUE(loaded) << loaded.error().describe();
    return std::move(*loaded);
  }

  static inline std::filesystem::path dir_;
};

bool is_bvh(const BehaviorEntry& b) { return std::filesystem::path(b.clip).extension() == ".bvh"; }

TEST_F(SkeletonGroupsTest, AmcAndBvhSkeletonsFallIntoSeparateContiguousGroups) {
  const LoadedIndex index = load("both.db");
  ASSERT_GE(index.groups.size(), 2u);
  EXPECT_EQ(index.groups.front().query, index.query_skeleton);
  int covered = 0;
  ASSERT_EQ(index.ranges.size(), index.groups.size());
  for (const auto& group : index.ranges) {
    EXPECT_EQ(group.begin, covered);
    EXPECT_LT(group.begin, group.end);
    covered = group.end;
    // A group holds one format's skeletons only; the first (the query skeleton's) CMU's.
    const bool bvh = is_bvh(index.behaviors[static_cast<std::size_t>(group.begin)]);
    for (int b = group.begin; b < group.end; ++b) EXPECT_EQ(is_bvh(index.behaviors[static_cast<std::size_t>(b)]), bvh);
    if (&group == &index.ranges.front()) {
      EXPECT_FALSE(bvh);
    }
  }
  EXPECT_EQ(covered, index.set->size());
  EXPECT_EQ(index.behaviors.size(), static_cast<std::size_t>(index.set->size()));

  // rank() over a group's range is the full ranking restricted to it.
  const auto& b = index.behaviors[static_cast<std::size_t>(index.ranges[1].begin)];
  auto take = test::take_of(b);
  ASSERT_TRUE(take) << take.error().describe();
  auto models = take_models(index, *take, true);
  ASSERT_TRUE(models);
  auto metric = make_metric("dspm-pca", RetrievalSettings{});
  ASSERT_TRUE(metric);
  RankOptions options;
  options.top_n = 0;
  options.jvh = true;
  const auto all = rank(models->front(), *index.set, **metric, options);
  ASSERT_TRUE(all);
  options.begin = index.ranges[1].begin;
  options.end = index.ranges[1].end;
  options.top_n = 5;
  const auto some = rank(models->front(), *index.set, **metric, options);
  ASSERT_TRUE(some);
  std::vector<Match> expected;
  for (const auto& m : *all) {
    if (m.index >= options.begin && m.index < options.end && expected.size() < 5) expected.push_back(m);
  }
  ASSERT_EQ(some->size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ((*some)[i].index, expected[i].index);
    EXPECT_DOUBLE_EQ((*some)[i].score, expected[i].score);
  }
  // min_score leaves out what scores below it.
  options.begin = 0;
  options.end = -1;
  options.top_n = 10;
  options.min_score = (*all)[2].score;
  const auto above = rank(models->front(), *index.set, **metric, options);
  ASSERT_TRUE(above);
  ASSERT_EQ(above->size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ((*above)[i].index, (*all)[i].index);
  options.begin = 3;
  options.end = 2;
  EXPECT_FALSE(rank(models->front(), *index.set, **metric, options));
}

// The groups' models made on several threads are exactly those made on one, in group
// order, and a take no group can use fails the same way.
// The index's skeleton rows: each counts the behaviours whose clips use it, and with no
// query skeleton set the query skeleton is that of the subject with the most clips.
TEST_F(SkeletonGroupsTest, SkeletonRowsCountTheirBehavioursAndTheLargestSubjectGivesTheQuerySkeleton) {
  auto index = Index::open(dir_ / "both.db", false);
  ASSERT_TRUE(index);
  auto behaviors = index->behaviors();
  ASSERT_TRUE(behaviors);
  auto skeletons = index->skeletons();
  ASSERT_TRUE(skeletons);
  ASSERT_GE(skeletons->size(), 3u);  // subjects 2 and 13's ASF, the cgspeed BVH
  std::map<std::int64_t, int> counted;
  std::map<std::string, std::set<std::string>> clips_of_subject;
  for (const auto& b : *behaviors) ++counted[b.skeleton_id];
  int total = 0;
  for (std::size_t i = 0; i < skeletons->size(); ++i) {
    const auto& s = (*skeletons)[i];
    if (i > 0) {
      EXPECT_LT((*skeletons)[i - 1].id, s.id);
    }
    EXPECT_EQ(s.behaviors, counted[s.id]) << s.name;
    EXPECT_FALSE(s.definition.empty());
    total += s.behaviors;
  }
  EXPECT_EQ(total, static_cast<int>(behaviors->size()));
  // The subject is the trial name's prefix ("13" of 13_11.amc and 13_11.bvh alike).
  auto json = index->query_skeleton_json();
  ASSERT_TRUE(json);
  ASSERT_TRUE(json->has_value());
  std::map<std::string, int> clips;
  std::map<std::string, std::set<std::int64_t>> skeletons_of;
  std::set<std::string> seen;
  for (const auto& b : *behaviors) {
    if (!seen.insert(b.clip).second) continue;
    const std::string stem = std::filesystem::path(b.clip).stem().string();
    const std::string subject = stem.substr(0, stem.find('_'));
    ++clips[subject];
    skeletons_of[subject].insert(b.skeleton_id);
  }
  const auto largest = std::max_element(clips.begin(), clips.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  EXPECT_EQ(largest->first, "13");
  const auto chosen = std::find_if(skeletons->begin(), skeletons->end(), [&](const SkeletonEntry& s) { return s.definition == **json; });
  ASSERT_NE(chosen, skeletons->end());
  EXPECT_EQ(skeletons_of[largest->first].count(chosen->id), 1u) << chosen->name;
  // The ASF skeleton, as the groups' first (AmcAndBvhSkeletonsFallIntoSeparateContiguousGroups).
  EXPECT_NE(json->value().find("\"lhumerus\""), std::string::npos) << chosen->name;
}

TEST_F(SkeletonGroupsTest, GroupModelsOnSeveralThreadsAreThoseOfOne) {
  const LoadedIndex index = load("both.db");
  ASSERT_GE(index.groups.size(), 2u);
  const auto& b = index.behaviors.back();
  auto take = test::take_of(b);
  ASSERT_TRUE(take) << take.error().describe();
  const auto one = take_models(index, *take, false, 1);
  ASSERT_TRUE(one) << one.error().describe();
  ASSERT_EQ(one->size(), index.groups.size());
  for (const int threads : {2, 3}) {
    const auto many = take_models(index, *take, false, threads);
    ASSERT_TRUE(many) << many.error().describe();
    ASSERT_EQ(many->size(), one->size());
    for (std::size_t g = 0; g < one->size(); ++g) {
      EXPECT_EQ((*many)[g].features, (*one)[g].features) << "group " << g;
      EXPECT_EQ((*many)[g].pca.basis, (*one)[g].pca.basis) << "group " << g;
      EXPECT_EQ((*many)[g].velocity_histogram, (*one)[g].velocity_histogram) << "group " << g;
    }
  }
  // Groups differ in their skeletons, so their models do.
  EXPECT_NE((*one)[0].features, (*one)[1].features);
  Take brief = *take;  // 0.1 s: too short for any group
  const std::size_t keep = static_cast<std::size_t>(std::count_if(
      brief.times_s.begin(), brief.times_s.end(), [&](double t) { return t - brief.times_s.front() < 0.1; }));
  brief.times_s.resize(keep);
  brief.poses.resize(keep);
  const auto short_one = take_models(index, brief, false, 1);
  const auto short_many = take_models(index, brief, false, 2);
  ASSERT_FALSE(short_one);
  ASSERT_FALSE(short_many);
  EXPECT_EQ(short_many.error().describe(), short_one.error().describe());
  EXPECT_NE(short_many.error().describe().find("at least 0.25 s"), std::string::npos) << short_many.error().describe();
}

// run_take_query hands back the take's features on the query skeleton from its own
// retargeting: the same as take_features, with the same hits, grouped or on one skeleton.
TEST_F(SkeletonGroupsTest, ATakeQueryGivesItsQueryFeaturesWithoutRetargetingAgain) {
  for (const char* db : {"both.db", "one.db"}) {
    const LoadedIndex index = load(db);
    auto take = test::take_of(index.behaviors.front());
    ASSERT_TRUE(take) << take.error().describe();
    const auto expected = take_features(index, *take);
    ASSERT_TRUE(expected) << expected.error().describe();
    for (const bool one_skeleton : {false, true}) {
      SCOPED_TRACE(std::string(db) + (one_skeleton ? ", one skeleton" : ", groups"));
      QuerySettings settings;
      settings.one_skeleton = one_skeleton;
      const auto plain = run_take_query(index, *take, settings);
      ASSERT_TRUE(plain) << plain.error().describe();
      FeatureMatrix features;
      const auto hits = run_take_query(index, *take, settings, &features);
      ASSERT_TRUE(hits) << hits.error().describe();
      EXPECT_EQ(features, *expected);
      ASSERT_EQ(hits->size(), plain->size());
      for (std::size_t h = 0; h < hits->size(); ++h) {
        EXPECT_EQ((*hits)[h].behavior.id, (*plain)[h].behavior.id);
        EXPECT_EQ((*hits)[h].match.score, (*plain)[h].match.score);
      }
    }
  }
}

TEST_F(SkeletonGroupsTest, ATakeMadeExactlyFromABvhBehaviourFindsItOnItsOwnSkeleton) {
  const LoadedIndex index = load("both.db");
  int tried = 0, grouped = 0, single = 0, grouped_ranks = 0, single_ranks = 0;
  for (std::size_t i = 0; i < index.behaviors.size(); ++i) {
    const auto& b = index.behaviors[i];
    if (!is_bvh(b)) continue;
    auto take = test::take_of(b);  // undistorted
    ASSERT_TRUE(take) << take.error().describe();
    // A hit: the behaviour or its AMC twin (the same trial, overlapping in time).
    auto hit = [&](const BehaviorEntry& h) {
      if (h.id == b.id) return true;
      const auto stem = [](const std::string& p) { return std::filesystem::path(p).stem().string(); };
      const double overlap = std::min(h.end_frame / h.fps, b.end_frame / b.fps) -
                             std::max(h.start_frame / h.fps, b.start_frame / b.fps);
      return stem(h.clip) == stem(b.clip) && overlap >= 0.5 * std::min(h.duration_s(), b.duration_s());
    };
    QuerySettings settings;
    settings.method = "dspm-pca";
    settings.jvh = true;
    settings.limbs = LimbChoice::all();
    settings.top = 100000;
    for (const bool one : {false, true}) {
      settings.one_skeleton = one;
      const auto hits = run_take_query(index, *take, settings);
      ASSERT_TRUE(hits) << hits.error().describe();
      int position = 0;
      while (position < static_cast<int>(hits->size()) && !hit((*hits)[static_cast<std::size_t>(position)].behavior)) ++position;
      (one ? single_ranks : grouped_ranks) += position + 1;
      // The merged top 3 is the head of the merged full ranking.
      QuerySettings top3 = settings;
      top3.top = 3;
      const auto head = run_take_query(index, *take, top3);
      ASSERT_TRUE(head);
      ASSERT_EQ(head->size(), 3u);
      for (std::size_t r = 0; r < 3; ++r) EXPECT_EQ((*head)[r].behavior.id, (*hits)[r].behavior.id);
      (one ? single : grouped) += position < 3 ? 1 : 0;
    }
    ++tried;
  }
  std::cout << "[ takes ] of " << tried << " BVH behaviours, in the top 3: " << grouped
            << " with skeleton groups, " << single << " on the query skeleton only (ranks summed "
            << grouped_ranks << " and " << single_ranks << ")\n";
  ASSERT_GE(tried, 10);
  EXPECT_GE(grouped * 10, tried * 9);
  EXPECT_GE(grouped, single + tried / 5);
  EXPECT_LT(grouped_ranks * 2, single_ranks);
}

TEST_F(SkeletonGroupsTest, QueryCommandTakesOneSkeleton) {
  const LoadedIndex index = load("both.db");
  const auto& b = index.behaviors[static_cast<std::size_t>(index.ranges.back().begin)];
  auto take = test::take_of(b);
  ASSERT_TRUE(take) << take.error().describe();
  const auto path = dir_ / "bvh.take.csv";
  ASSERT_TRUE(write_take(*take, path));
  const std::string query = "query --db " + (dir_ / "both.db").string() + " --take " + path.string() +
                            " --method dspm-pca --limbs all --top 5 --json";
  for (const bool one : {false, true}) {
    QuerySettings settings;
    settings.method = "dspm-pca";
    settings.limbs = LimbChoice::all();
    settings.top = 5;
    settings.one_skeleton = one;
    const auto expected = run_take_query(index, path, settings);
    ASSERT_TRUE(expected) << expected.error().describe();
    const CliRun cli = run(query + (one ? " --one-skeleton" : ""));
    ASSERT_EQ(cli.status, 0) << cli.err;
    const auto hits = nlohmann::json::parse(cli.out);
    ASSERT_EQ(hits.size(), expected->size());
    for (std::size_t r = 0; r < hits.size(); ++r) {
      EXPECT_EQ(hits[r]["id"].get<std::int64_t>(), (*expected)[r].behavior.id) << one << " " << r;
    }
  }
  EXPECT_EQ(run("query --db " + (dir_ / "both.db").string() + " --example " + b.clip + " --one-skeleton").status, 2);
}

TEST_F(SkeletonGroupsTest, AOneSkeletonIndexRanksAsWithoutGroups) {
  const LoadedIndex index = load("one.db");
  ASSERT_EQ(index.groups.size(), 1u);
  EXPECT_EQ(index.ranges.front().begin, 0);
  EXPECT_EQ(index.ranges.front().end, index.set->size());
  for (std::size_t i = 1; i < index.behaviors.size(); ++i) EXPECT_LT(index.behaviors[i - 1].id, index.behaviors[i].id);
  for (std::size_t i = 0; i < index.behaviors.size(); i += 7) {
    const auto& b = index.behaviors[i];
    auto take = test::take_of(b);
    ASSERT_TRUE(take) << take.error().describe();
    QuerySettings settings;  // the defaults: DTW + Jvh, automatic limbs
    settings.top = 20;
    const auto grouped = run_take_query(index, *take, settings);
    ASSERT_TRUE(grouped) << grouped.error().describe();
    auto features = take_features(index, *take);
    ASSERT_TRUE(features);
    const auto plain = run_query(index, *features, settings);
    ASSERT_TRUE(plain);
    ASSERT_EQ(grouped->size(), plain->size());
    for (std::size_t r = 0; r < plain->size(); ++r) {
      EXPECT_EQ((*grouped)[r].behavior.id, (*plain)[r].behavior.id);
      EXPECT_EQ((*grouped)[r].match.score, (*plain)[r].match.score);
    }
  }
}

}  // namespace
}  // namespace ps
