// Retrieval on real CMU motion: 3 s windows of ten clips as pseudo-behaviours. Every
// window queried by itself ranks itself first under every metric, with and without
// the joint velocity histogram; the fast rankings agree with the reference
// implementations; limb weights follow the moving limbs.
#include <gtest/gtest.h>

#include "retrieval/rank.hpp"
#include "retrieval/reference.hpp"
#include "retrieval/weights.hpp"
#include "windows.hpp"

namespace ps {
namespace {

const ModelSet& real_set() {
  static const ModelSet set = [] {
    auto built = ModelSet::build(test::real_models(), {});
    EXPECT_TRUE(built);
    return built ? std::move(*built) : ModelSet{};
  }();
  return set;
}

TEST(RetrievalRealData, WindowsLoaded) {
  ASSERT_GE(test::real_windows().size(), 30u) << "real CMU clips missing under " << test::data_dir();
  EXPECT_EQ(real_set().size(), static_cast<int>(test::real_windows().size()));
}

TEST(RetrievalRealData, EveryWindowRanksItselfFirst) {
  const ModelSet& set = real_set();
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
  const ModelSet& set = real_set();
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
