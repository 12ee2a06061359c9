// PPCA segmentation on synthetic signals: settings checks, a change of regime is cut
// near the change, a stationary signal is not cut, short input stays whole, segments
// tile the input, and H means what it says (about D on the model's own distribution).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include <Eigen/Eigenvalues>

#include "segment/segment.hpp"

namespace ps {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Standard normal numbers from mt19937 by Box-Muller: mt19937's output is fixed by the
// standard, std::normal_distribution's is not, so the signals are the same everywhere.
class Normal {
 public:
  explicit Normal(std::uint32_t seed) : rng_(seed) {}
  double operator()() {
    const double u1 = (static_cast<double>(rng_()) + 1.0) / 4294967297.0;
    const double u2 = static_cast<double>(rng_()) / 4294967296.0;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }

 private:
  std::mt19937 rng_;
};

// A mocap-like regime: three periodic latent signals mixed into `dims` values around a
// mean, plus a little noise.
struct Regime {
  Eigen::MatrixXd mixing;
  Eigen::VectorXd mean;
  Eigen::Vector3d hz;

  static Regime random(Normal& normal, int dims, double scale, const Eigen::Vector3d& hz) {
    Regime regime{Eigen::MatrixXd(dims, 3), Eigen::VectorXd(dims), hz};
    for (int i = 0; i < dims; ++i) {
      regime.mean[i] = 0.3 * normal();
      for (int k = 0; k < 3; ++k) regime.mixing(i, k) = scale * normal();
    }
    return regime;
  }
  void fill(SegmentInput& out, int first, int last, Normal& normal) const {
    for (int f = first; f < last; ++f) {
      const double t = f / 120.0;
      const Eigen::Vector3d z(std::sin(2 * kPi * hz[0] * t), std::sin(2 * kPi * hz[1] * t + 1.0),
                              std::cos(2 * kPi * hz[2] * t));
      Eigen::VectorXd x = mean + mixing * z;
      for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += 0.005 * normal();
      out.row(f) = x.cast<float>().transpose();
    }
  }
};

constexpr int kDims = 42;

SegmentInput two_regimes(int first_frames, int second_frames, std::uint32_t seed) {
  Normal normal(seed);
  const Regime a = Regime::random(normal, kDims, 0.1, {1.0, 1.7, 0.6});
  const Regime b = Regime::random(normal, kDims, 0.1, {2.3, 0.8, 1.3});
  SegmentInput x(first_frames + second_frames, kDims);
  a.fill(x, 0, first_frames, normal);
  b.fill(x, first_frames, first_frames + second_frames, normal);
  return x;
}

SegmentInput one_regime(int frames, std::uint32_t seed) {
  Normal normal(seed);
  const Regime a = Regime::random(normal, kDims, 0.1, {1.0, 1.7, 0.6});
  SegmentInput x(frames, kDims);
  a.fill(x, 0, frames, normal);
  return x;
}

void expect_tiling(const std::vector<Segment>& segments, int frames) {
  ASSERT_FALSE(segments.empty());
  EXPECT_EQ(segments.front().start_frame, 0);
  EXPECT_EQ(segments.back().end_frame, frames);
  for (std::size_t i = 0; i < segments.size(); ++i) {
    EXPECT_LT(segments[i].start_frame, segments[i].end_frame);
    if (i > 0) {
      EXPECT_EQ(segments[i].start_frame, segments[i - 1].end_frame);
    }
  }
}

TEST(SegmentSettings, DefaultsAreValidAndMatchThePaperWindowsAt120Fps) {
  const SegmentSettings settings;
  EXPECT_TRUE(settings.validate());
  const PpcaWindows windows = PpcaWindows::from(settings, 120.0);
  EXPECT_EQ(windows.model_frames, 150);
  EXPECT_EQ(windows.test_frames, 150);
  EXPECT_EQ(windows.step_frames, 10);
  EXPECT_TRUE(windows.validate());
  // Other rates keep the durations.
  const PpcaWindows at60 = PpcaWindows::from(settings, 60.0);
  EXPECT_EQ(at60.model_frames, 75);
  EXPECT_EQ(at60.step_frames, 5);
}

TEST(SegmentSettings, RejectsOutOfRangeValues) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto rejected = [](auto change) {
    SegmentSettings settings;
    change(settings);
    const Status status = settings.validate();
    if (status) return false;
    EXPECT_EQ(status.error().kind, ErrorKind::usage);
    EXPECT_FALSE(status.error().message.empty());
    return true;
  };
  EXPECT_TRUE(rejected([](SegmentSettings& s) { s.model_window_s = 0.0; }));
  EXPECT_TRUE(rejected([&](SegmentSettings& s) { s.model_window_s = nan; }));
  EXPECT_TRUE(rejected([](SegmentSettings& s) { s.test_window_s = -1.0; }));
  EXPECT_TRUE(rejected([](SegmentSettings& s) { s.test_window_s = 1e6; }));
  EXPECT_TRUE(rejected([&](SegmentSettings& s) { s.step_s = inf; }));
  EXPECT_TRUE(rejected([](SegmentSettings& s) { s.step_s = 2.0; }));  // longer than windows
  EXPECT_TRUE(rejected([](SegmentSettings& s) { s.variance_kept = 0.0; }));
  EXPECT_TRUE(rejected([](SegmentSettings& s) { s.variance_kept = 1.5; }));
  EXPECT_TRUE(rejected([&](SegmentSettings& s) { s.variance_kept = nan; }));
  EXPECT_TRUE(rejected([](SegmentSettings& s) { s.peak_threshold = 0.0; }));
  EXPECT_TRUE(rejected([](SegmentSettings& s) { s.peak_ratio = 1.0; }));
  EXPECT_TRUE(rejected([](SegmentSettings& s) { s.peak_ratio = -3.0; }));
  EXPECT_TRUE(rejected([&](SegmentSettings& s) { s.peak_ratio = inf; }));
  EXPECT_FALSE(rejected([](SegmentSettings& s) { s.peak_ratio = 0.0; }));
  EXPECT_TRUE(rejected([&](SegmentSettings& s) { s.peak_threshold = inf; }));
  EXPECT_TRUE(rejected([](SegmentSettings& s) { s.min_variance = 0.0; }));
  EXPECT_TRUE(rejected([&](SegmentSettings& s) { s.min_variance = nan; }));
  EXPECT_TRUE(rejected([](SegmentSettings& s) {
    s.representation = static_cast<SegmentRepresentation>(7);
  }));
  // Edges that are allowed.
  EXPECT_FALSE(rejected([](SegmentSettings& s) { s.variance_kept = 1.0; }));
  EXPECT_FALSE(rejected([](SegmentSettings& s) { s.step_s = s.model_window_s; }));
}

TEST(SegmentFeatures, RejectsBadWindowsAndBadData) {
  const SegmentInput x = one_regime(400, 1);
  PpcaWindows windows;
  windows.model_frames = 1;
  auto result = segment_features(x, windows);
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().kind, ErrorKind::usage);
  windows = PpcaWindows{};
  windows.step_frames = 0;
  EXPECT_FALSE(segment_features(x, windows));
  windows = PpcaWindows{};
  windows.peak_threshold = -1.0;
  EXPECT_FALSE(segment_features(x, windows));

  SegmentInput bad = x;
  bad(123, 7) = std::numeric_limits<float>::quiet_NaN();
  result = segment_features(bad, PpcaWindows{});
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().kind, ErrorKind::bad_input);
  EXPECT_NE(result.error().message.find("123"), std::string::npos) << result.error().message;
  bad(123, 7) = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(segment_features(bad, PpcaWindows{}));

  const SegmentInput no_values(300, 0);
  EXPECT_FALSE(segment_features(no_values, PpcaWindows{}));
}

TEST(SegmentFeatures, EmptyInputHasNoSegments) {
  const SegmentInput empty(0, kDims);
  auto result = segment_features(empty, PpcaWindows{});
  ASSERT_TRUE(result) << result.error().describe();
  EXPECT_TRUE(result->empty());
}

TEST(SegmentFeatures, CutsTwoRegimesNearTheChange) {
  for (std::uint32_t seed : {11u, 12u, 13u}) {
    const SegmentInput x = two_regimes(600, 600, seed);
    std::vector<PpcaSample> trace;
    auto segments = segment_features(x, PpcaWindows{}, &trace);
    ASSERT_TRUE(segments) << segments.error().describe();
    expect_tiling(*segments, 1200);
    ASSERT_EQ(segments->size(), 2u) << "seed " << seed;
    EXPECT_NEAR((*segments)[0].end_frame, 600, 30) << "seed " << seed;
    ASSERT_FALSE(trace.empty());
    EXPECT_EQ(trace.front().model_frames, 150);
    EXPECT_EQ(trace.front().segment_start, 0);
  }
}

TEST(SegmentFeatures, CutsEveryChangeOfAThreeRegimeSignal) {
  Normal normal(21);
  const Regime a = Regime::random(normal, kDims, 0.1, {1.0, 1.7, 0.6});
  const Regime b = Regime::random(normal, kDims, 0.1, {2.3, 0.8, 1.3});
  SegmentInput x(1500, kDims);
  a.fill(x, 0, 500, normal);
  b.fill(x, 500, 1000, normal);
  a.fill(x, 1000, 1500, normal);  // back to the first behaviour
  auto segments = segment_features(x, PpcaWindows{});
  ASSERT_TRUE(segments) << segments.error().describe();
  expect_tiling(*segments, 1500);
  ASSERT_EQ(segments->size(), 3u);
  EXPECT_NEAR((*segments)[0].end_frame, 500, 30);
  EXPECT_NEAR((*segments)[1].end_frame, 1000, 30);
}

TEST(SegmentFeatures, DoesNotCutAStationarySignal) {
  for (std::uint32_t seed : {31u, 32u}) {
    const SegmentInput x = one_regime(1800, seed);
    auto segments = segment_features(x, PpcaWindows{});
    ASSERT_TRUE(segments) << segments.error().describe();
    ASSERT_EQ(segments->size(), 1u) << "seed " << seed;
    EXPECT_EQ((*segments)[0], (Segment{0, 1800}));
  }
  // A signal that never moves: every variance is at the floor, H stays 0.
  const SegmentInput still = SegmentInput::Constant(900, kDims, 0.25f);
  auto segments = segment_features(still, PpcaWindows{});
  ASSERT_TRUE(segments) << segments.error().describe();
  EXPECT_EQ(segments->size(), 1u);
}

TEST(SegmentFeatures, ShortInputStaysWhole) {
  // K0 + T + 2 steps = 320 frames are needed for a cut; 319 frames of two regimes
  // stay one segment.
  const SegmentInput x = two_regimes(160, 159, 41);
  auto segments = segment_features(x, PpcaWindows{});
  ASSERT_TRUE(segments) << segments.error().describe();
  ASSERT_EQ(segments->size(), 1u);
  EXPECT_EQ((*segments)[0], (Segment{0, 319}));
  const SegmentInput one_frame = one_regime(1, 42);
  segments = segment_features(one_frame, PpcaWindows{});
  ASSERT_TRUE(segments) << segments.error().describe();
  EXPECT_EQ(*segments, (std::vector<Segment>{{0, 1}}));
}

TEST(SegmentFeatures, IsDeterministic) {
  const SegmentInput x = two_regimes(700, 900, 51);
  std::vector<PpcaSample> first_trace;
  std::vector<PpcaSample> second_trace;
  auto first = segment_features(x, PpcaWindows{}, &first_trace);
  auto second = segment_features(x, PpcaWindows{}, &second_trace);
  ASSERT_TRUE(first && second);
  EXPECT_EQ(*first, *second);
  ASSERT_EQ(first_trace.size(), second_trace.size());
  for (std::size_t i = 0; i < first_trace.size(); ++i) {
    EXPECT_EQ(first_trace[i].h, second_trace[i].h);
  }
}

TEST(SegmentFeatures, SegmentsAreNoShorterThanTheWindowsOnNoisyData) {
  // A random walk has no behaviours, but whatever cuts it gets must leave K0 + step
  // frames before a cut and T + step after it.
  Normal normal(61);
  SegmentInput x(3000, 12);
  Eigen::VectorXd position = Eigen::VectorXd::Zero(12);
  for (int f = 0; f < 3000; ++f) {
    for (int i = 0; i < 12; ++i) position[i] += 0.01 * normal();
    x.row(f) = position.cast<float>().transpose();
  }
  for (const double ratio : {0.0, 1.01}) {
    SCOPED_TRACE(ratio);
    PpcaWindows windows;
    windows.peak_ratio = ratio;    // 0: by R
    windows.peak_threshold = 1.0;  // cut eagerly
    auto segments = segment_features(x, windows);
    ASSERT_TRUE(segments) << segments.error().describe();
    expect_tiling(*segments, 3000);
    EXPECT_GT(segments->size(), 1u);
    for (std::size_t i = 0; i < segments->size(); ++i) {
      const int frames = (*segments)[i].frames();
      if (i + 1 < segments->size()) {
        EXPECT_GE(frames, windows.model_frames + windows.step_frames);
      } else {
        EXPECT_GE(frames, windows.test_frames + windows.step_frames);
      }
    }
  }
}

// H the slow way: the PPCA model of frames [start, start + k), explicitly inverted,
// and the test frames' distances one by one.
double reference_h(const SegmentInput& data, const PpcaSample& sample, const PpcaWindows& w) {
  const Eigen::MatrixXd model =
      data.middleRows(sample.segment_start, sample.model_frames).cast<double>();
  const Eigen::RowVectorXd mean = model.colwise().mean();
  const Eigen::MatrixXd centred = model.rowwise() - mean;
  const Eigen::MatrixXd covariance = centred.transpose() * centred / sample.model_frames;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(covariance);
  Eigen::VectorXd values = solver.eigenvalues().cwiseMax(0.0).reverse();  // descending
  const Eigen::Index dims = values.size();
  Eigen::Index kept = 1;
  while (kept < dims && values.head(kept).sum() < w.variance_kept * values.sum()) ++kept;
  EXPECT_EQ(kept, sample.kept_dims);
  double sigma2 = kept < dims ? values.tail(dims - kept).mean() : 0.0;
  sigma2 = std::max(sigma2, w.min_variance);
  EXPECT_NEAR(sigma2, sample.noise_variance, 1e-9 * std::max(1.0, sigma2));
  for (Eigen::Index i = 0; i < dims; ++i) values[i] = i < kept ? std::max(values[i], sigma2) : sigma2;
  const Eigen::MatrixXd vectors = solver.eigenvectors().rowwise().reverse();
  const Eigen::MatrixXd inverse =
      vectors * values.cwiseInverse().asDiagonal() * vectors.transpose();
  double sum = 0.0;
  for (int f = 0; f < w.test_frames; ++f) {
    const Eigen::RowVectorXd x =
        data.row(sample.segment_start + sample.model_frames + f).cast<double>() - mean;
    sum += x * inverse * x.transpose();
  }
  return sum / w.test_frames;
}

TEST(SegmentFeatures, HMatchesADirectComputation) {
  const SegmentInput x = two_regimes(600, 600, 81);
  const PpcaWindows windows;
  std::vector<PpcaSample> trace;
  auto segments = segment_features(x, windows, &trace);
  ASSERT_TRUE(segments) << segments.error().describe();
  ASSERT_GT(trace.size(), 40u);
  for (std::size_t i = 0; i < trace.size(); i += 7) {
    const double expected = reference_h(x, trace[i], windows);
    EXPECT_NEAR(trace[i].h, expected, 1e-6 * expected) << "sample " << i;
  }
}

TEST(SegmentFeatures, HIsAboutTheDimensionOnTheModelsOwnDistribution) {
  // Independent isotropic Gaussian frames: the model's directions are all noise and
  // the mean squared Mahalanobis distance of fresh frames is of the order of D (more,
  // since 150 frames estimate 42 variances only roughly: the smallest come out low).
  Normal normal(71);
  SegmentInput x(1200, kDims);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(0.1 * normal());
  const PpcaWindows windows;
  std::vector<PpcaSample> trace;
  auto segments = segment_features(x, windows, &trace);
  ASSERT_TRUE(segments) << segments.error().describe();
  EXPECT_EQ(segments->size(), 1u);
  ASSERT_GT(trace.size(), 10u);
  for (const PpcaSample& sample : trace) {
    EXPECT_GT(sample.h, 0.8 * kDims);
    EXPECT_LT(sample.h, 2.5 * kDims);
    EXPECT_GT(sample.kept_dims, kDims / 2);  // no direction dominates
  }
  EXPECT_NEAR(reference_h(x, trace[3], windows), trace[3].h, 1e-6 * trace[3].h);
}

}  // namespace
}  // namespace ps
