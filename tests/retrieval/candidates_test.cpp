// The candidate stage on real CMU windows: ranking only some behaviours gives exactly
// the full ranking's order of them (every metric, with and without Jvh; rank fusion's
// pose measure among them), bad candidate lists are usage errors, and the
// nearest-neighbour index finds each behaviour from its own features, deterministically.
#include <gtest/gtest.h>

#include <algorithm>

#include "retrieval/candidates.hpp"
#include "retrieval/group_rank.hpp"
#include "retrieval/metric.hpp"
#include "retrieval/rank.hpp"
#include "windows.hpp"

namespace ps {
namespace {

// Every other behaviour and every fifth, and the query's own.
std::vector<int> some_of(const ModelSet& set, int query) {
  std::vector<int> out;
  for (int b = 0; b < set.size(); ++b) {
    if (b % 2 == 0 || b % 5 == 0 || b == query) out.push_back(b);
  }
  return out;
}

std::vector<Match> full_ranking(const RetrievalModel& query, const ModelSet& set, const Metric& metric, bool jvh) {
  RankOptions options;
  options.top_n = 0;
  options.jvh = jvh;
  auto ranked = rank(query, set, metric, options);
  EXPECT_TRUE(ranked) << ranked.error().describe();
  return ranked ? *ranked : std::vector<Match>{};
}

std::vector<Match> only(const std::vector<Match>& ranking, const std::vector<int>& members) {
  std::vector<Match> out;
  for (const Match& m : ranking) {
    if (std::binary_search(members.begin(), members.end(), m.index)) out.push_back(m);
  }
  return out;
}

TEST(Candidates, RankingAmongCandidatesIsTheFullRankingOfThem) {
  const ModelSet& set = test::real_set();
  ASSERT_GE(set.size(), 30);
  for (const std::string_view name : {"dtw", "msm", "dspm-pca", "sm-pca"}) {
    auto metric = make_metric(name, {});
    ASSERT_TRUE(metric);
    for (const bool jvh : {false, true}) {
      for (int q = 1; q < set.size(); q += 7) {
        const RetrievalModel query = set.as_query(q);
        const std::vector<int> members = some_of(set, q);
        const auto expected = only(full_ranking(query, set, **metric, jvh), members);
        for (const int threads : {1, 2}) {
          RankOptions options;
          options.jvh = jvh;
          options.top_n = 10;
          options.threads = threads;
          options.candidates = members;
          auto staged = rank(query, set, **metric, options);
          ASSERT_TRUE(staged) << staged.error().describe();
          ASSERT_EQ(staged->size(), 10u) << name;
          for (std::size_t r = 0; r < staged->size(); ++r) {
            EXPECT_EQ((*staged)[r].index, expected[r].index) << name << " query " << q << " rank " << r;
            EXPECT_DOUBLE_EQ((*staged)[r].score, expected[r].score) << name;
          }
          EXPECT_EQ(staged->front().index, q) << name;
        }
      }
    }
  }
}

// Rank fusion: the pose measure (DTW) ranks among the candidates, the movement measure
// (MSM) every behaviour, so that what MSM finds outside the candidates stays; rank()
// and rank_groups() agree.
TEST(Candidates, FusionRanksItsPoseMeasureAmongTheCandidates) {
  const ModelSet& set = test::real_set();
  auto fused = make_metric("fuse-dtw-msm", {});
  auto dtw = make_metric("dtw", {});
  auto msm = make_metric("msm", {});
  ASSERT_TRUE(fused && dtw && msm);
  const FusedParts& parts = *(*fused)->fused();
  const int depth = 3 * parts.k;
  int outside = 0;
  for (int q = 3; q < set.size(); q += 11) {
    const RetrievalModel query = set.as_query(q);
    std::vector<int> members;  // every fourth behaviour, and the query
    for (int b = 0; b < set.size(); ++b) {
      if (b % 4 == 0 || b == q) members.push_back(b);
    }
    // 1-based ranks (those below the depth share depth + 1): DTW's among the members,
    // MSM's over the set.
    std::vector<int> pose(static_cast<std::size_t>(set.size()), depth + 1), move = pose;
    const auto pose_ranking = only(full_ranking(query, set, **dtw, false), members);
    const auto move_ranking = full_ranking(query, set, **msm, false);
    for (auto [ranking, ranks] : {std::pair{&pose_ranking, &pose}, std::pair{&move_ranking, &move}}) {
      for (std::size_t r = 0; r < ranking->size() && r < static_cast<std::size_t>(depth); ++r) {
        (*ranks)[static_cast<std::size_t>((*ranking)[r].index)] = static_cast<int>(r) + 1;
      }
    }
    RankOptions options;
    options.top_n = 20;  // more than the members: MSM's best of the others follow them
    options.candidates = members;
    auto staged = rank(query, set, **fused, options);
    ASSERT_TRUE(staged) << staged.error().describe();
    ASSERT_EQ(staged->size(), 20u);
    EXPECT_EQ(staged->front().index, q);
    for (const Match& m : *staged) {
      const auto i = static_cast<std::size_t>(m.index);
      EXPECT_DOUBLE_EQ(m.distance, parts.distance(pose[i], move[i])) << m.index;
      outside += !std::binary_search(members.begin(), members.end(), m.index);
    }
    const std::vector<RetrievalModel> models = {query};
    auto grouped = rank_groups(set, {}, models, **fused, options, LimbChoice::all());
    ASSERT_TRUE(grouped) << grouped.error().describe();
    ASSERT_EQ(grouped->size(), staged->size());
    for (std::size_t r = 0; r < staged->size(); ++r) EXPECT_EQ((*grouped)[r].index, (*staged)[r].index);
  }
  EXPECT_GT(outside, 0);  // MSM's finds outside the candidates came through
}

TEST(Candidates, BadListsAreUsageErrorsAndOnlyTheRangeCounts) {
  const ModelSet& set = test::real_set();
  auto metric = make_metric("msm", {});
  ASSERT_TRUE(metric);
  const RetrievalModel query = set.as_query(0);
  for (const std::vector<int>& bad : {std::vector<int>{3, 2}, std::vector<int>{1, 1}, std::vector<int>{-1, 4},
                                      std::vector<int>{0, set.size()}}) {
    RankOptions options;
    options.candidates = bad;
    auto ranked = rank(query, set, **metric, options);
    ASSERT_FALSE(ranked);
    EXPECT_EQ(ranked.error().kind, ErrorKind::usage);
    EXPECT_NE(ranked.error().message.find("candidate"), std::string::npos) << ranked.error().message;
  }
  // Candidates outside [begin, end) are left out; none inside: no matches.
  const std::vector<int> members = {0, 5, 10, 20, 30};
  RankOptions options;
  options.candidates = members;
  options.begin = 4;
  options.end = 21;
  auto ranked = rank(query, set, **metric, options);
  ASSERT_TRUE(ranked);
  std::vector<int> found;
  for (const Match& m : *ranked) found.push_back(m.index);
  std::sort(found.begin(), found.end());
  EXPECT_EQ(found, (std::vector<int>{5, 10, 20}));
  options.begin = 1;
  options.end = 5;
  ranked = rank(query, set, **metric, options);
  ASSERT_TRUE(ranked);
  EXPECT_TRUE(ranked->empty());
}

TEST(CandidateIndex, EachBehaviourFindsItselfAndBuildsAreDeterministic) {
  const ModelSet& set = test::real_set();
  auto first = CandidateIndex::build(set);
  auto second = CandidateIndex::build(set);
  ASSERT_TRUE(first && second) << (first ? "" : first.error().describe());
  EXPECT_EQ((*first)->size(), set.size());
  EXPECT_EQ((*first)->dims(), CandidateSettings{}.dims);
  int nearer_than_half = 0;
  for (int b = 0; b < set.size(); ++b) {
    const RetrievalModel query = set.as_query(b);
    // The query's embedding is the stored behaviour's.
    EXPECT_LT(((*first)->embed(query) - (*first)->embed(set, b)).norm(), 1e-3f) << b;
    const std::vector<int> near = (*first)->nearest(query, 5);
    ASSERT_EQ(near.size(), 5u);
    EXPECT_TRUE(std::is_sorted(near.begin(), near.end()));
    EXPECT_TRUE(std::binary_search(near.begin(), near.end(), b)) << b;
    EXPECT_EQ(near, (*second)->nearest(query, 5));
    // Windows of the same clip (six each, consecutive) are nearer than most others.
    const auto same_clip = std::count_if(near.begin(), near.end(), [&](int c) { return c != b && std::abs(c - b) < 6; });
    nearer_than_half += same_clip >= 1;
  }
  EXPECT_GT(nearer_than_half, set.size() / 2);
  // Asking for the whole set (or more) gives every behaviour.
  const std::vector<int> all = (*first)->nearest(set.as_query(0), set.size() + 3);
  ASSERT_EQ(all.size(), static_cast<std::size_t>(set.size()));
  EXPECT_EQ(all.back(), set.size() - 1);
  // Several query models: the union of their neighbours.
  const std::vector<RetrievalModel> two = {set.as_query(0), set.as_query(set.size() - 1)};
  const std::vector<int> both = (*first)->nearest(two, 3);
  EXPECT_TRUE(std::binary_search(both.begin(), both.end(), 0));
  EXPECT_TRUE(std::binary_search(both.begin(), both.end(), set.size() - 1));
}

TEST(CandidateIndex, SettingsOutOfRangeAreUsageErrors) {
  const ModelSet& set = test::real_set();
  CandidateSettings settings;
  settings.dims = 0;
  auto built = CandidateIndex::build(set, settings);
  ASSERT_FALSE(built);
  EXPECT_EQ(built.error().kind, ErrorKind::usage);
  EXPECT_NE(built.error().message.find("dims"), std::string::npos);
  settings = {};
  settings.frames = 2;  // at most 84 dimensions
  settings.dims = 85;
  EXPECT_FALSE(CandidateIndex::build(set, settings));
  settings = {};
  settings.frames = 0;
  EXPECT_FALSE(CandidateIndex::build(set, settings));
  settings = {};
  settings.graph_degree = 1;
  EXPECT_FALSE(CandidateIndex::build(set, settings));
}

}  // namespace
}  // namespace ps
