// GP-LVM (gplvm.hpp) on real CMU windows: bad settings and inputs first, then the
// analytic gradient against central differences, the likelihood rising during
// L-BFGS, reconstruction of the training frames, and sm-gplvm / dspm-gplvm ranking
// every window first against itself.
#include <cmath>

#include <gtest/gtest.h>

#include "retrieval/gplvm.hpp"
#include "retrieval/metric.hpp"
#include "retrieval/rank.hpp"
#include "windows.hpp"

namespace ps {
namespace {

Eigen::MatrixXd centred(const FeatureMatrix& features, const std::vector<int>& frames) {
  Eigen::MatrixXd y(static_cast<Eigen::Index>(frames.size()), features.cols());
  for (std::size_t i = 0; i < frames.size(); ++i) y.row(static_cast<Eigen::Index>(i)) = features.row(frames[i]).cast<double>();
  return y.rowwise() - y.colwise().mean();
}

TEST(Gplvm, RejectsBadSettingsAndInputs) {
  GplvmSettings settings;
  settings.latent_dims = 0;
  EXPECT_FALSE(settings.validate());
  settings = {};
  settings.frames = 1;
  EXPECT_FALSE(settings.validate());
  settings = {};
  settings.min_noise_variance = 0;
  EXPECT_FALSE(settings.validate());
  RetrievalSettings retrieval;
  retrieval.gplvm_alpha = -1;
  EXPECT_FALSE(retrieval.validate());

  const FeatureMatrix& w = test::real_windows().at(0);
  EXPECT_FALSE(train_gplvm(w, {3}, GplvmSettings{}));           // one frame
  EXPECT_FALSE(train_gplvm(w, {0, 1, 9999}, GplvmSettings{}));  // out of range
  GplvmParams params;
  params.frames = {0, 1};
  params.latent = Eigen::MatrixXd::Zero(2, 2);
  params.noise_variance = 0;  // not positive
  EXPECT_FALSE(build_gplvm_model(w, params));
  params.noise_variance = 1e-4;
  params.frames = {0, 5000};
  EXPECT_FALSE(build_gplvm_model(w, params));
}

TEST(Gplvm, EvenlySpacedTrainingFrames) {
  EXPECT_EQ(gplvm_training_frames(3, 50), (std::vector<int>{0, 1, 2}));
  const auto frames = gplvm_training_frames(90, 50);
  ASSERT_EQ(frames.size(), 50u);
  EXPECT_EQ(frames.front(), 0);
  EXPECT_EQ(frames.back(), 89);
  for (std::size_t i = 1; i < frames.size(); ++i) EXPECT_GT(frames[i], frames[i - 1]);
}

TEST(Gplvm, GradientMatchesCentralDifferences) {
  const FeatureMatrix& w = test::real_windows().at(3);
  const auto frames = gplvm_training_frames(static_cast<int>(w.rows()), 20);
  const Eigen::MatrixXd y = centred(w, frames);
  for (int q : {2, 5}) {
    // A point away from the initialisation, so every term of the gradient matters.
    const Eigen::Index n = y.rows();
    Eigen::VectorXd x(n * q + 4);
    for (Eigen::Index i = 0; i < n * q; ++i) x(i) = std::sin(0.7 * static_cast<double>(i) + q);
    x.tail(4) << std::log(0.03), std::log(0.8), std::log(2e-3), std::log(4e-4);
    Eigen::VectorXd grad;
    const double value = gplvm_objective(y, x, q, 1e-6, &grad);
    ASSERT_TRUE(std::isfinite(value));
    ASSERT_EQ(grad.size(), x.size());
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double h = 1e-6;
      Eigen::VectorXd up = x, down = x;
      up(i) += h;
      down(i) -= h;
      const double numeric =
          (gplvm_objective(y, up, q, 1e-6, nullptr) - gplvm_objective(y, down, q, 1e-6, nullptr)) / (2 * h);
      EXPECT_NEAR(grad(i), numeric, 1e-4 * std::max(1.0, std::abs(numeric))) << "q " << q << " entry " << i;
    }
  }
}

TEST(Gplvm, LikelihoodRisesAndTrainingFramesAreReconstructed) {
  int checked = 0;
  for (std::size_t b = 0; b < test::real_windows().size(); b += 7) {
    const FeatureMatrix& w = test::real_windows()[b];
    const auto frames = gplvm_training_frames(static_cast<int>(w.rows()), 50);
    GplvmTrainReport report;
    auto params = train_gplvm(w, frames, GplvmSettings{}, &report);
    ASSERT_TRUE(params) << params.error().describe();
    // E (the negative log likelihood plus the latent prior) falls monotonically over
    // the recorded improvements and clearly below the PCA start.
    ASSERT_GE(report.history.size(), 3u);
    for (std::size_t i = 1; i < report.history.size(); ++i) EXPECT_LT(report.history[i], report.history[i - 1]);
    EXPECT_LT(report.final_objective, report.initial_objective - 10.0) << "window " << b;
    EXPECT_EQ(params->latent_dims(), 2);
    EXPECT_GE(params->noise_variance, 1e-6);

    auto model = build_gplvm_model(w, *params);
    ASSERT_TRUE(model) << model.error().describe();
    ASSERT_EQ(model->points(), static_cast<int>(frames.size()));
    // Each training frame is predicted at its own latent point to within a few cm
    // (RMS over the 14 joints), and its own point is the best one (eq. 6).
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const Eigen::RowVectorXd x = w.row(frames[i]).cast<double>();
      const double rms = std::sqrt((model->means.row(static_cast<Eigen::Index>(i)) - x).squaredNorm() / 14.0);
      EXPECT_LT(rms, 0.03) << "window " << b << " frame " << frames[i];
      const double own = model->log_norm(static_cast<Eigen::Index>(i)) +
                         model->inv_two_var(static_cast<Eigen::Index>(i)) *
                             (model->means.row(static_cast<Eigen::Index>(i)) - x).squaredNorm();
      EXPECT_NEAR(model->error(x), own, 1e-6 * std::abs(own) + 1e-3);
    }
    // A frame of a different clip is far less probable (by a factor e^20) than a
    // training frame.
    const Eigen::RowVectorXd other = test::real_windows()[(b + 20) % test::real_windows().size()].row(0).cast<double>();
    EXPECT_GT(model->error(other), model->error(w.row(frames[0]).cast<double>()) + 20.0);
    ++checked;
  }
  EXPECT_GE(checked, 4);
}

const ModelSet& gplvm_set() {
  static const ModelSet set = [] {
    std::vector<RetrievalModel> models = test::real_models();
    for (RetrievalModel& m : models) {
      const auto frames = gplvm_training_frames(static_cast<int>(m.features.rows()), 50);
      auto params = train_gplvm(m.features, frames, GplvmSettings{});
      EXPECT_TRUE(params);
      auto model = build_gplvm_model(m.features, *params);
      EXPECT_TRUE(model);
      m.gplvm = std::make_shared<const GplvmModel>(std::move(*model));
    }
    auto built = ModelSet::build(std::move(models), {});
    EXPECT_TRUE(built);
    return built ? std::move(*built) : ModelSet{};
  }();
  return set;
}

TEST(Gplvm, EveryWindowRanksItselfFirst) {
  const ModelSet& set = gplvm_set();
  ASSERT_GE(set.size(), 30);
  ASSERT_EQ(set.missing_gplvm(), 0);
  for (std::string_view name : {"sm-gplvm", "dspm-gplvm"}) {
    auto metric = make_metric(name, {});
    ASSERT_TRUE(metric) << metric.error().describe();
    // DSPM trains the query's own model per query: every other window keeps the
    // test short under the sanitizers.
    const int step = name == "dspm-gplvm" ? 2 : 1;
    for (bool jvh : {false, true}) {
      int first = 0, queried = 0;
      for (int b = 0; b < set.size(); b += step) {
        RankOptions options;
        options.top_n = 5;
        options.jvh = jvh;
        auto ranked = rank(set.as_query(b), set, **metric, options);
        ASSERT_TRUE(ranked) << ranked.error().describe();
        ASSERT_FALSE(ranked->empty());
        EXPECT_GE(ranked->front().distance, 0.0);
        first += ranked->front().index == b;
        ++queried;
      }
      EXPECT_EQ(first, queried) << name << " jvh " << jvh;
    }
  }
}

TEST(Gplvm, SetWithoutModelsGivesAClearError) {
  auto built = ModelSet::build(test::real_models(), {});
  ASSERT_TRUE(built);
  for (std::string_view name : {"sm-gplvm", "dspm-gplvm"}) {
    auto metric = make_metric(name, {});
    ASSERT_TRUE(metric);
    auto ranked = rank(built->as_query(0), *built, **metric, {});
    ASSERT_FALSE(ranked);
    EXPECT_EQ(ranked.error().kind, ErrorKind::unsupported);
    EXPECT_NE(ranked.error().message.find("re-import with --gplvm"), std::string::npos);
  }
}

}  // namespace
}  // namespace ps
