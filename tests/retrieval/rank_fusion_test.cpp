// Rank fusion (fuse-dtw-msm, fuse-dspm-msm) on real CMU windows: a window finds
// itself first, and rank_groups' fused ranking is exactly the fusion of the parts'
// own full rankings.
#include <gtest/gtest.h>

#include <cmath>

#include <algorithm>

#include "retrieval/group_rank.hpp"
#include "retrieval/rank.hpp"
#include "windows.hpp"

namespace ps {
namespace {

std::vector<int> full_ranks(const RetrievalModel& query, const ModelSet& set, std::string_view name) {
  auto metric = make_metric(name, {});
  EXPECT_TRUE(metric);
  RankOptions options;
  options.top_n = 0;
  auto ranked = rank(query, set, **metric, options);
  EXPECT_TRUE(ranked);
  std::vector<int> out(static_cast<std::size_t>(set.size()));
  for (std::size_t r = 0; r < ranked->size(); ++r) out[static_cast<std::size_t>((*ranked)[r].index)] = static_cast<int>(r) + 1;
  return out;
}

TEST(RankFusion, WindowsFindThemselvesAndGroupsFuseTheFullRanks) {
  const ModelSet& set = test::real_set();
  ASSERT_GE(set.size(), 30);
  const std::vector<GroupRange> groups = {{0, set.size() / 2}, {set.size() / 2, set.size()}};
  for (auto [name, pose] : {std::pair{"fuse-dtw-msm", "dtw"}, std::pair{"fuse-dspm-msm", "dspm-pca"}}) {
    auto metric = make_metric(name, {});
    ASSERT_TRUE(metric) << metric.error().describe();
    const FusedParts* parts = (*metric)->fused();
    ASSERT_NE(parts, nullptr);
    for (int b = 0; b < set.size(); b += 5) {
      const RetrievalModel query = set.as_query(b);
      RankOptions options;
      options.top_n = 5;
      auto one = rank(query, set, **metric, options);  // prepare()'s path
      ASSERT_TRUE(one && !one->empty());
      EXPECT_EQ(one->front().index, b) << name;
      EXPECT_EQ(one->front().distance, 0.0);
      // Two groups, the same model for both: the whole set's ranks.
      const std::vector<RetrievalModel> models = {query, query};
      options.top_n = 0;
      auto fused = rank_groups(set, groups, models, **metric, options, LimbChoice::all());
      ASSERT_TRUE(fused) << fused.error().describe();
      ASSERT_EQ(fused->size(), static_cast<std::size_t>(set.size()));
      const auto pose_rank = full_ranks(query, set, pose);
      const auto move_rank = full_ranks(query, set, "msm");
      for (const Match& m : *fused) {
        const auto i = static_cast<std::size_t>(m.index);
        EXPECT_DOUBLE_EQ(m.distance, parts->distance(pose_rank[i], move_rank[i])) << name << " " << m.index;
        EXPECT_GE(m.distance, 0.0);
        EXPECT_LT(m.distance, 1.0);
      }
      EXPECT_TRUE(std::is_sorted(fused->begin(), fused->end(), ranks_before));
      EXPECT_EQ(fused->front().index, b);
      options.top_n = 5;
      auto top = rank_groups(set, groups, models, **metric, options, LimbChoice::all());
      ASSERT_TRUE(top);
      ASSERT_EQ(top->size(), 5u);
      EXPECT_EQ(top->front().index, b);
    }
  }
}

// The movement measure's weight: 1 treats both measures alike; below 1 a behaviour the
// pose measure ranks first and the movement measure far down beats the reverse, and
// both first is still distance 0. A weight out of range is a usage error.
TEST(RankFusion, TheMovementWeightTipsTiesTowardsThePoseMeasure) {
  for (const double weight : {1.0, 0.25}) {
    RetrievalSettings settings;
    settings.fusion_move_weight = weight;
    ASSERT_TRUE(settings.validate());
    auto metric = make_metric("fuse-dtw-msm", settings);
    ASSERT_TRUE(metric) << metric.error().describe();
    const FusedParts* parts = (*metric)->fused();
    ASSERT_NE(parts, nullptr);
    EXPECT_EQ(parts->move_weight, weight);
    EXPECT_EQ(parts->distance(1, 1), 0.0);
    const double pose_first = parts->distance(1, 25), move_first = parts->distance(25, 1);
    if (weight == 1.0) {
      EXPECT_DOUBLE_EQ(pose_first, move_first);
    } else {
      EXPECT_LT(pose_first, move_first);
    }
    EXPECT_LT(parts->distance(1, 25), parts->distance(2, 25));  // each rank still counts
    EXPECT_LT(parts->distance(2, 1), parts->distance(2, 25));
  }
  for (const double bad : {0.0, -1.0, 1000.0, std::nan("")}) {
    RetrievalSettings settings;
    settings.fusion_move_weight = bad;
    const auto valid = settings.validate();
    ASSERT_FALSE(valid);
    EXPECT_NE(valid.error().message.find("fusion weight"), std::string::npos);
  }
}

}  // namespace
}  // namespace ps
