// Retrieval on real CMU motion: 3 s windows of ten clips as pseudo-behaviours. Every
// window queried by itself ranks itself first under every metric, with and without
// the joint velocity histogram; the fast rankings agree with the reference
// implementations; limb weights follow the moving limbs.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "retrieval/rank.hpp"
#include "retrieval/reference.hpp"
#include "retrieval/weights.hpp"
#include "windows.hpp"

namespace ps {
namespace {

TEST(RetrievalRealData, WindowsLoaded) {
  ASSERT_GE(test::real_windows().size(), 30u) << "real CMU clips missing under " << test::data_dir();
  EXPECT_EQ(test::real_set().size(), static_cast<int>(test::real_windows().size()));
}

TEST(RetrievalRealData, EveryWindowRanksItselfFirst) {
  const ModelSet& set = test::real_set();
  ASSERT_GT(set.size(), 0);
  for (std::string_view name : {"dspm-pca", "sm-pca", "msm", "dtw"}) {
    auto metric = make_metric(name, {});
    ASSERT_TRUE(metric);
    for (bool jvh : {false, true}) {
      int first = 0;
      for (int b = 0; b < set.size(); ++b) {
        RankOptions options;
        options.top_n = 5;
        options.jvh = jvh;
        auto ranked = rank(set.as_query(b), set, **metric, options);
        ASSERT_TRUE(ranked) << ranked.error().describe();
        ASSERT_FALSE(ranked->empty());
        EXPECT_EQ(ranked->front().index, b) << name << " jvh " << jvh;
        first += ranked->front().index == b;
      }
      EXPECT_EQ(first, set.size()) << name;
    }
  }
}

TEST(RetrievalRealData, FastMatchesReference) {
  const ModelSet& set = test::real_set();
  ASSERT_GT(set.size(), 10);
  const RetrievalSettings settings;
  for (std::string_view name : {"dspm-pca", "sm-pca", "msm", "dtw"}) {
    auto metric = make_metric(name, settings);
    ASSERT_TRUE(metric);
    for (int q = 0; q < set.size(); q += 9) {
      // A query that is not in the set: the window's second half.
      const RetrievalModel query = make_model(set.model(q).features.bottomRows(45));
      for (int variant = 0; variant < 3; ++variant) {
        RankOptions options;
        options.jvh = variant >= 1;
        if (variant == 2) options.weights = auto_limb_weights(query.velocity_histogram);
        auto fast = rank(query, set, **metric, options);
        auto slow = reference_rank(name, query, set, settings, options);
        ASSERT_TRUE(fast && slow);
        ASSERT_EQ(fast->size(), slow->size());
        for (std::size_t i = 0; i < fast->size(); ++i) {
          EXPECT_EQ((*fast)[i].index, (*slow)[i].index) << name << " query " << q << " variant " << variant;
          EXPECT_NEAR((*fast)[i].distance, (*slow)[i].distance, 1e-4 * (*slow)[i].distance + 1e-9) << name << " query " << q;
          EXPECT_NEAR((*fast)[i].score, (*slow)[i].score, 1e-4 * std::abs((*slow)[i].score) + 1e-9) << name;
        }
      }
    }
  }
}

// The bounds that prune the rankings hold on real motion for close matches (the
// window itself, its second half, a noisy copy), where they are tightest; MSM's is
// also close to the distance for the ten nearest, which is what keeps its exact
// evaluations few when an index holds many near-copies.
TEST(RetrievalRealData, LowerBoundsHoldForCloseMatches) {
  const ModelSet& set = test::real_set();
  ASSERT_GT(set.size(), 10);
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.003f);  // 3 mm
  std::vector<double> msm_tightness;
  for (std::string_view name : {"dspm-pca", "sm-pca", "msm"}) {
    auto metric = make_metric(name, {});
    ASSERT_TRUE(metric);
    for (int q = 0; q < set.size(); q += 7) {
      const FeatureMatrix& window = set.model(q).features;
      FeatureMatrix noisy = window;
      for (Eigen::Index i = 0; i < noisy.size(); ++i) noisy.data()[i] += noise(rng);
      const std::vector<RetrievalModel> queries = {set.as_query(q), make_model(window.bottomRows(45)),
                                                   make_model(std::move(noisy))};
      for (std::size_t v = 0; v < queries.size(); ++v) {
        for (const bool weighted : {false, true}) {
          const Eigen::VectorXf weights = auto_limb_weights(queries[v].velocity_histogram);
          const auto prepared = (*metric)->prepare(queries[v], set, weighted ? &weights : nullptr);
          std::vector<double> bounds(static_cast<std::size_t>(set.size())), exact(bounds.size());
          prepared->lower_bounds(bounds);
          for (int b = 0; b < set.size(); ++b) {
            exact[static_cast<std::size_t>(b)] = prepared->distance(b, INFINITY);
            EXPECT_LE(bounds[static_cast<std::size_t>(b)], exact[static_cast<std::size_t>(b)] + 1e-12)
                << name << " query " << q << " variant " << v << " weighted " << weighted << " behaviour " << b;
          }
          if (name != "msm" || weighted) continue;
          std::vector<int> order(bounds.size());
          std::iota(order.begin(), order.end(), 0);
          std::sort(order.begin(), order.end(), [&](int a, int b) { return exact[static_cast<std::size_t>(a)] < exact[static_cast<std::size_t>(b)]; });
          for (int i = 0; i < 10; ++i) {
            const auto b = static_cast<std::size_t>(order[static_cast<std::size_t>(i)]);
            if (exact[b] > 1e-3) msm_tightness.push_back(bounds[b] / exact[b]);
          }
        }
      }
    }
  }
  ASSERT_GT(msm_tightness.size(), 20u);
  std::sort(msm_tightness.begin(), msm_tightness.end());
  const double median = msm_tightness[msm_tightness.size() / 2];
  // Measured: median 0.99, least 0.83 (the bound from tr(N^-1) alone: down to 1/5).
  EXPECT_GT(median, 0.9);
  EXPECT_GT(msm_tightness.front(), 0.5);
}

TEST(RetrievalRealData, AutoLimbWeightsFollowTheMotion) {
  // Every window moves: the most active limb weighs 1 and none falls below the floor.
  for (const FeatureMatrix& w : test::real_windows()) {
    const RetrievalModel m = make_model(w);
    const Eigen::VectorXf weights = auto_limb_weights(m.velocity_histogram, 0.1f);
    EXPECT_FLOAT_EQ(weights.maxCoeff(), 1.0f);
    EXPECT_GE(weights.minCoeff(), 0.1f);
  }
}

}  // namespace
}  // namespace ps
