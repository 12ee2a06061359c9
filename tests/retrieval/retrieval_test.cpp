// Retrieval metrics on synthetic data: invalid settings, models and options first,
// then the metrics' properties (identity, symmetry, exact subspace reconstruction,
// pruning never changing results, unit weights equal to none).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "features/velocity_histogram.hpp"
#include "retrieval/dtw.hpp"
#include "retrieval/rank.hpp"
#include "retrieval/reference.hpp"
#include "retrieval/subspace_error.hpp"
#include "retrieval/weights.hpp"

namespace ps {
namespace {

// A smooth random trajectory: a few sinusoids per dimension around a body-like offset.
FeatureMatrix random_motion(std::mt19937& rng, int frames) {
  std::normal_distribution<float> normal(0.0f, 1.0f);
  FeatureMatrix out(frames, kFeatureDims);
  for (int k = 0; k < kFeatureDims; ++k) {
    const float offset = 0.5f * normal(rng), amp = 0.1f * normal(rng), freq = 0.05f + 0.02f * std::abs(normal(rng));
    const float phase = normal(rng);
    for (int f = 0; f < frames; ++f) {
      out(f, k) = offset + amp * std::sin(freq * static_cast<float>(f) + phase) + 0.005f * normal(rng);
    }
  }
  return out;
}

std::vector<RetrievalModel> random_models(std::mt19937& rng, int count, int min_frames, int max_frames) {
  std::uniform_int_distribution<int> length(min_frames, max_frames);
  std::vector<RetrievalModel> models;
  for (int i = 0; i < count; ++i) models.push_back(make_model(random_motion(rng, length(rng))));
  return models;
}

ModelSet build(std::vector<RetrievalModel> models, const RetrievalSettings& settings = {}) {
  auto set = ModelSet::build(std::move(models), settings);
  EXPECT_TRUE(set) << (set ? "" : set.error().describe());
  return std::move(*set);
}

const std::vector<std::string> kMetrics = {"dspm-pca", "sm-pca", "msm", "dtw"};

TEST(RetrievalSettings, Validation) {
  EXPECT_TRUE(RetrievalSettings{}.validate());
  auto bad = [](auto change) {
    RetrievalSettings s;
    change(s);
    const Status status = s.validate();
    return !status && status.error().kind == ErrorKind::usage;
  };
  EXPECT_TRUE(bad([](RetrievalSettings& s) { s.subspace_dims = 0; }));
  EXPECT_TRUE(bad([](RetrievalSettings& s) { s.subspace_dims = 43; }));
  EXPECT_TRUE(bad([](RetrievalSettings& s) { s.samples = 0; }));
  EXPECT_TRUE(bad([](RetrievalSettings& s) { s.alpha = 0; }));
  EXPECT_TRUE(bad([](RetrievalSettings& s) { s.alpha = std::nan(""); }));
  EXPECT_TRUE(bad([](RetrievalSettings& s) { s.msm_alpha = -1; }));
  EXPECT_TRUE(bad([](RetrievalSettings& s) { s.dtw_band = 0; }));
  EXPECT_TRUE(bad([](RetrievalSettings& s) { s.dtw_band = INFINITY; }));
  // The paper's defaults.
  const RetrievalSettings defaults;
  EXPECT_EQ(defaults.subspace_dims, 5);
  EXPECT_EQ(defaults.samples, 50);
  EXPECT_NEAR(kPaperRuleAlphaPerSquareMetre, 0.25, 1e-12);  // 0.01 per (D range / 10)^2, D range 2 m
  EXPECT_EQ(defaults.alpha, 4.0);  // chosen by eval
}

TEST(RetrievalMetric, NamesAndFactory) {
  for (std::string_view name : metric_names()) {
    auto metric = make_metric(name, {});
    ASSERT_TRUE(metric) << name;
    EXPECT_EQ((*metric)->name(), name);
  }
  auto unknown = make_metric("cosine", {});
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().kind, ErrorKind::usage);
  RetrievalSettings bad;
  bad.samples = -3;
  EXPECT_FALSE(make_metric("msm", bad));
}

TEST(RetrievalModelSet, RejectsMalformedModels) {
  std::mt19937 rng(1);
  auto models = random_models(rng, 3, 20, 30);
  models[1].features.resize(0, kFeatureDims);
  auto set = ModelSet::build(models, {});
  ASSERT_FALSE(set);
  EXPECT_NE(set.error().message.find("behaviour 1"), std::string::npos);
  models = random_models(rng, 2, 20, 30);
  models[0].velocity_histogram.resize(3);
  EXPECT_FALSE(ModelSet::build(models, {}));
  models = random_models(rng, 2, 20, 30);
  models[1].features(3, 4) = NAN;
  EXPECT_FALSE(ModelSet::build(models, {}));
}

TEST(RetrievalRank, RejectsBadQueryAndOptions) {
  std::mt19937 rng(2);
  const ModelSet set = build(random_models(rng, 4, 20, 30));
  auto metric = make_metric("dspm-pca", {});
  ASSERT_TRUE(metric);
  RetrievalModel query = make_model(random_motion(rng, 25));
  RankOptions options;
  options.weights = Eigen::VectorXf::Ones(10);
  EXPECT_FALSE(rank(query, set, **metric, options));
  options.weights = Eigen::VectorXf::Ones(kFeatureDims);
  options.weights(5) = 0;
  EXPECT_FALSE(rank(query, set, **metric, options));
  options = {};
  options.threads = 0;
  EXPECT_FALSE(rank(query, set, **metric, options));
  RetrievalModel empty;
  EXPECT_FALSE(rank(empty, set, **metric, {}));
}

TEST(RetrievalLimbs, ParseAndWeights) {
  auto limbs = parse_limbs("left_arm,torso");
  ASSERT_TRUE(limbs);
  EXPECT_EQ(*limbs, (std::vector<Limb>{Limb::left_arm, Limb::torso}));
  EXPECT_FALSE(parse_limbs("left_arm,left_arm"));
  EXPECT_FALSE(parse_limbs("tail"));
  EXPECT_FALSE(parse_limbs(""));
  auto all = parse_limbs("all");
  ASSERT_TRUE(all);
  EXPECT_EQ(all->size(), 5u);
  const Eigen::VectorXf w = limb_weights(*limbs, 0.2f);
  const int hand = 3 * static_cast<int>(FeatureJoint::left_hand);
  const int knee = 3 * static_cast<int>(FeatureJoint::right_knee);
  const int head = 3 * static_cast<int>(FeatureJoint::head);
  EXPECT_EQ(w(hand), 1.0f);
  EXPECT_EQ(w(head + 2), 1.0f);
  EXPECT_EQ(w(knee + 1), 0.2f);
  // Every feature joint belongs to exactly one limb.
  std::vector<int> seen(kFeatureJointCount, 0);
  for (int l = 0; l < kLimbCount; ++l) {
    for (int j : limb_joints(static_cast<Limb>(l))) ++seen[static_cast<std::size_t>(j)];
  }
  EXPECT_EQ(seen, std::vector<int>(kFeatureJointCount, 1));
  // Auto: only the right hand moves -> right arm 1, everything else the floor.
  Eigen::VectorXf jvh = Eigen::VectorXf::Zero(kFeatureDims);
  jvh(3 * static_cast<int>(FeatureJoint::right_hand)) = 2.0f;
  const Eigen::VectorXf a = auto_limb_weights(jvh, 0.1f);
  EXPECT_EQ(a(3 * static_cast<int>(FeatureJoint::right_elbow)), 1.0f);
  EXPECT_EQ(a(hand), 0.1f);
  EXPECT_EQ(auto_limb_weights(Eigen::VectorXf::Zero(kFeatureDims)), Eigen::VectorXf::Ones(kFeatureDims));
  // A limb moving half as much weighs the cube, 1/8.
  jvh(3 * static_cast<int>(FeatureJoint::left_hand)) = 1.0f;
  const Eigen::VectorXf half = auto_limb_weights(jvh, 0.1f);
  EXPECT_FLOAT_EQ(half(3 * static_cast<int>(FeatureJoint::left_shoulder)), 0.125f);
  EXPECT_FLOAT_EQ(half(3 * static_cast<int>(FeatureJoint::right_shoulder)), 1.0f);
}

TEST(RetrievalProperties, SamplingIsReproducibleAndDistinct) {
  const auto a = sample_frames(200, 50, 7), b = sample_frames(200, 50, 7), c = sample_frames(200, 50, 8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  ASSERT_EQ(a.size(), 50u);
  for (std::size_t i = 1; i < a.size(); ++i) EXPECT_LT(a[i - 1], a[i]);
  EXPECT_GE(a.front(), 0);
  EXPECT_LT(a.back(), 200);
  EXPECT_EQ(sample_frames(7, 50, 1), (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
}

TEST(RetrievalProperties, DtwIdentityAndSymmetry) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 6; ++trial) {
    const FeatureMatrix a = random_motion(rng, 20 + 13 * trial), b = random_motion(rng, 57 - 5 * trial);
    for (double band : {0.05, 0.1, 0.3, 1.0}) {
      EXPECT_NEAR(dtw_distance(a, a, band), 0.0, 1e-6);
      EXPECT_GT(dtw_distance(a, b, band), 0.01);
      EXPECT_EQ(dtw_distance(a, b, band), dtw_distance(b, a, band)) << band;
      // A narrower band can only raise the distance.
      EXPECT_LE(dtw_distance(a, b, 1.0), dtw_distance(a, b, band) + 1e-9);
    }
  }
  // Constant sequences one metre apart in one dimension: every frame costs 1.
  FeatureMatrix zero = FeatureMatrix::Zero(10, kFeatureDims), one = zero;
  one.col(4).setOnes();
  EXPECT_NEAR(dtw_distance(zero, one, 0.1), 1.0, 1e-6);
}

TEST(RetrievalProperties, PcaReconstructsItsOwnSubspace) {
  std::mt19937 rng(4);
  const FeatureMatrix motion = random_motion(rng, 80);
  const PcaModel pca = fit_pca(motion, 5);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  FeatureMatrix inside(30, kFeatureDims);
  for (int r = 0; r < 30; ++r) {
    Eigen::VectorXf z(5);
    for (int c = 0; c < 5; ++c) z(c) = normal(rng);
    inside.row(r) = (pca.mean + pca.basis * z).transpose();
  }
  EXPECT_LT(max_reconstruction_error(inside, pca.basis, pca.mean, nullptr, INFINITY), 1e-5);
  const Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(kFeatureDims, 0.1, 2.0);
  EXPECT_LT(max_reconstruction_error(inside, pca.basis, pca.mean, &w, INFINITY), 1e-5);
  // A point off the subspace by 0.3 m along a direction orthogonal to it.
  Eigen::VectorXf off = Eigen::VectorXf::Random(kFeatureDims);
  off -= pca.basis * (pca.basis.transpose() * off);
  off = 0.3f * off.normalized();
  FeatureMatrix outside = (pca.mean + off).transpose();
  EXPECT_NEAR(max_reconstruction_error(outside, pca.basis, pca.mean, nullptr, INFINITY), 0.3, 1e-5);
}

TEST(RetrievalProperties, JvhSimilarityOfItselfIsOne) {
  std::mt19937 rng(5);
  auto models = random_models(rng, 5, 30, 60);
  const Eigen::VectorXf h = models[2].velocity_histogram;
  EXPECT_NEAR(histogram_similarity(h, h), 1.0, 1e-9);
  const ModelSet set = build(models);
  const auto sims = jvh_similarities(h, set, nullptr);
  // The set keeps the histograms in float: its 42-term sums agree to ~1e-7.
  EXPECT_NEAR(sims[2], 1.0, 1e-6);
  for (int b = 0; b < set.size(); ++b) {
    EXPECT_NEAR(sims[static_cast<std::size_t>(b)], histogram_similarity(h, set.model(b).velocity_histogram), 1e-6);
  }
  EXPECT_NEAR(log_jvh_probability(1.0), 0.0, 1e-15);
  EXPECT_NEAR(log_jvh_probability(0.0), -1.0, 1e-15);
}

TEST(RetrievalProperties, MsmOfIdenticalSubspacesIsZero) {
  std::mt19937 rng(6);
  auto models = random_models(rng, 4, 40, 60);
  RetrievalModel query = models[1];
  // Same subspace, different frames: rotate the coefficients inside the subspace.
  query.features = (query.features.rowwise() - query.pca.mean.transpose()) * 1.7f;
  query.features.rowwise() += query.pca.mean.transpose();
  const ModelSet set = build(models);
  auto metric = make_metric("msm", {});
  ASSERT_TRUE(metric);
  const auto prepared = (*metric)->prepare(query, set, nullptr);
  EXPECT_NEAR(prepared->distance(1, INFINITY), 0.0, 1e-6);
  EXPECT_GT(prepared->distance(0, INFINITY), 1e-3);
}

// Each metric's fast ranking (bounds, abandoning, batching, threads) against the
// reference on random data: same top 10, distances within 1e-4 relative.
TEST(RetrievalProperties, FastRankingMatchesReference) {
  std::mt19937 rng(7);
  const RetrievalSettings settings;
  const ModelSet set = build(random_models(rng, 60, 25, 90), settings);
  for (const std::string& name : kMetrics) {
    auto metric = make_metric(name, settings);
    ASSERT_TRUE(metric);
    for (int trial = 0; trial < 4; ++trial) {
      const RetrievalModel query = make_model(random_motion(rng, 30 + 20 * trial));
      RankOptions options;
      options.jvh = trial % 2 == 1;
      options.threads = trial == 3 ? 2 : 1;
      if (trial == 2) options.weights = Eigen::VectorXf::LinSpaced(kFeatureDims, 0.1f, 1.0f);
      auto fast = rank(query, set, **metric, options);
      auto slow = reference_rank(name, query, set, settings, options);
      ASSERT_TRUE(fast && slow);
      ASSERT_EQ(fast->size(), 10u);
      ASSERT_EQ(slow->size(), 10u);
      for (std::size_t i = 0; i < 10; ++i) {
        EXPECT_EQ((*fast)[i].index, (*slow)[i].index) << name << " trial " << trial << " rank " << i;
        EXPECT_NEAR((*fast)[i].distance, (*slow)[i].distance, 1e-4 * std::abs((*slow)[i].distance) + 1e-9)
            << name << " trial " << trial;
      }
      // The lower bounds hold for every behaviour.
      const auto prepared = (*metric)->prepare(query, set, options.weights.size() ? &options.weights : nullptr);
      std::vector<double> bounds(static_cast<std::size_t>(set.size()));
      prepared->lower_bounds(bounds);
      for (int b = 0; b < set.size(); ++b) {
        EXPECT_LE(bounds[static_cast<std::size_t>(b)], prepared->distance(b, INFINITY) + 1e-12) << name << " " << b;
      }
    }
  }
}

// Large enough for rank() to split the work: two threads give exactly the one-thread
// ranking, and the bounds computed in parts equal the bounds computed at once.
TEST(RetrievalProperties, TwoThreadsRankExactlyLikeOne) {
  std::mt19937 rng(11);
  const RetrievalSettings settings;
  const ModelSet set = build(random_models(rng, 700, 25, 60), settings);
  for (const std::string& name : kMetrics) {
    auto metric = make_metric(name, settings);
    ASSERT_TRUE(metric);
    const RetrievalModel query = make_model(random_motion(rng, 40));
    for (const bool jvh : {false, true}) {
      RankOptions one;
      one.jvh = jvh;
      one.top_n = 25;
      RankOptions two = one;
      two.threads = 2;
      auto a = rank(query, set, **metric, one);
      auto b = rank(query, set, **metric, two);
      ASSERT_TRUE(a && b);
      ASSERT_EQ(a->size(), 25u);
      ASSERT_EQ(b->size(), 25u);
      for (std::size_t i = 0; i < a->size(); ++i) {
        EXPECT_EQ((*a)[i].index, (*b)[i].index) << name << " rank " << i;
        EXPECT_EQ((*a)[i].score, (*b)[i].score) << name << " rank " << i;
      }
    }
    const auto prepared = (*metric)->prepare(query, set, nullptr);
    std::vector<double> whole(static_cast<std::size_t>(set.size())), parts(whole.size(), -1.0);
    prepared->lower_bounds(whole);
    for (int begin = 0; begin < set.size(); begin += 97) {
      ASSERT_TRUE(prepared->lower_bounds_part(parts, begin, std::min(begin + 97, set.size()))) << name;
    }
    // Equal up to float rounding: parts change how the products are blocked.
    for (std::size_t i = 0; i < whole.size(); ++i) EXPECT_NEAR(whole[i], parts[i], 1e-6 * (1 + whole[i])) << name << " " << i;
  }
}

TEST(RetrievalProperties, DtwBandAndBoundKeepBruteForceRanking) {
  std::mt19937 rng(8);
  RetrievalSettings settings;
  settings.dtw_band = 0.15;
  const ModelSet set = build(random_models(rng, 40, 20, 70), settings);
  auto metric = make_metric("dtw", settings);
  ASSERT_TRUE(metric);
  for (int trial = 0; trial < 5; ++trial) {
    const RetrievalModel query = make_model(random_motion(rng, 25 + 9 * trial));
    RankOptions options;
    options.top_n = 0;  // everything
    auto pruned = rank(query, set, **metric, RankOptions{});
    auto all = rank(query, set, **metric, options);
    ASSERT_TRUE(pruned && all);
    ASSERT_EQ(all->size(), 40u);
    std::vector<Match> brute;
    for (int b = 0; b < set.size(); ++b) {
      brute.push_back({b, dtw_distance(query.features, set.model(b).features, settings.dtw_band), 0, 0});
      brute.back().score = -brute.back().distance;
    }
    std::sort(brute.begin(), brute.end(), [](const Match& a, const Match& b) {
      return a.score != b.score ? a.score > b.score : a.index < b.index;
    });
    for (std::size_t i = 0; i < brute.size(); ++i) {
      EXPECT_EQ((*all)[i].index, brute[i].index);
      EXPECT_EQ((*all)[i].distance, brute[i].distance);
      if (i < pruned->size()) {
        EXPECT_EQ((*pruned)[i].index, brute[i].index);
      }
    }
  }
}

TEST(RetrievalProperties, UnitWeightsEqualUnweighted) {
  std::mt19937 rng(9);
  const ModelSet set = build(random_models(rng, 20, 30, 60));
  const RetrievalModel query = make_model(random_motion(rng, 45));
  for (const std::string& name : kMetrics) {
    auto metric = make_metric(name, {});
    ASSERT_TRUE(metric);
    RankOptions plain, unit;
    plain.jvh = unit.jvh = true;
    unit.weights = Eigen::VectorXf::Ones(kFeatureDims);
    auto a = rank(query, set, **metric, plain);
    auto b = rank(query, set, **metric, unit);
    ASSERT_TRUE(a && b);
    ASSERT_EQ(a->size(), b->size());
    for (std::size_t i = 0; i < a->size(); ++i) {
      EXPECT_EQ((*a)[i].index, (*b)[i].index) << name;
      EXPECT_NEAR((*a)[i].distance, (*b)[i].distance, 1e-6 * (*a)[i].distance + 1e-9) << name;
      EXPECT_NEAR((*a)[i].similarity, (*b)[i].similarity, 1e-9) << name;
    }
  }
}

TEST(RetrievalProperties, EveryMetricRanksABehaviourFirstAgainstItself) {
  std::mt19937 rng(10);
  const ModelSet set = build(random_models(rng, 25, 30, 80));
  for (const std::string& name : kMetrics) {
    auto metric = make_metric(name, {});
    ASSERT_TRUE(metric);
    for (int b = 0; b < set.size(); ++b) {
      for (bool jvh : {false, true}) {
        RankOptions options;
        options.top_n = 3;
        options.jvh = jvh;
        auto ranked = rank(set.as_query(b), set, **metric, options);
        ASSERT_TRUE(ranked);
        ASSERT_FALSE(ranked->empty());
        EXPECT_EQ(ranked->front().index, b) << name << " jvh " << jvh;
      }
    }
  }
}

}  // namespace
}  // namespace ps
