// Why a behaviour matched, in terms people can judge: after aligning the performance
// and the behaviour in time, how far apart their joints are, overall and per limb, and
// how much each limb moved in the performance (what --limbs auto weighs). The same for
// every metric, so that the page can say "joints 6 cm off on average; the arms made it".
#pragma once

#include <array>

#include <Eigen/Core>

#include "features/body_features.hpp"
#include "retrieval/weights.hpp"

namespace ps {

struct LimbMatch {
  double error_m = 0;  // mean distance of the limb's joints along the alignment
  double moved = 0;    // the limb's motion in the performance relative to the most active limb, 0..1
};

struct MatchExplanation {
  double mean_error_m = 0;  // mean distance of the 14 joints along the alignment
  std::array<LimbMatch, kLimbCount> limbs{};
};

// The band of the alignment, a fraction of the longer sequence: wider than the
// ranking's DTW band, since the explanation serves every metric, some of which ignore
// timing altogether.
constexpr double kExplainBand = 0.2;

// Aligns `performance` and `behaviour` (frames x 42, body-centred) by dynamic time
// warping on the mean joint distance and measures the joints along the path;
// `performance_histogram` is the performance's joint velocity histogram (42).
// Sequences longer than 400 frames are thinned evenly first.
MatchExplanation explain_match(const FeatureMatrix& performance, const FeatureMatrix& behaviour,
                               const Eigen::VectorXf& performance_histogram);

// A plain match quality from a mean joint error: 100 for identical motion, 50 at about
// 10 cm, 25 at 21 cm (100 exp(-error / 0.15 m)).
int match_quality(double error_m);

}  // namespace ps
