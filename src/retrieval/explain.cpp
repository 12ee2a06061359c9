#include "retrieval/explain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "retrieval/dtw.hpp"

namespace ps {

namespace {

constexpr int kMaxFrames = 400;

// Every k-th row so that at most kMaxFrames remain (the last row kept).
FeatureMatrix thinned(const FeatureMatrix& x) {
  if (x.rows() <= kMaxFrames) return x;
  FeatureMatrix out(kMaxFrames, x.cols());
  for (int i = 0; i < kMaxFrames; ++i) {
    out.row(i) = x.row(static_cast<Eigen::Index>(
        std::llround(static_cast<double>(i) * static_cast<double>(x.rows() - 1) / (kMaxFrames - 1))));
  }
  return out;
}

std::array<float, kFeatureJointCount> joint_distances(const FeatureMatrix& a, int i, const FeatureMatrix& b, int j) {
  std::array<float, kFeatureJointCount> d{};
  for (int k = 0; k < kFeatureJointCount; ++k) {
    d[static_cast<std::size_t>(k)] = (a.block<1, 3>(i, 3 * k) - b.block<1, 3>(j, 3 * k)).norm();
  }
  return d;
}

float mean_distance(const FeatureMatrix& a, int i, const FeatureMatrix& b, int j) {
  const auto d = joint_distances(a, i, b, j);
  float sum = 0;
  for (const float v : d) sum += v;
  return sum / kFeatureJointCount;
}

}  // namespace

MatchExplanation explain_match(const FeatureMatrix& performance_in, const FeatureMatrix& behaviour_in,
                               const Eigen::VectorXf& performance_histogram) {
  MatchExplanation out;
  const FeatureMatrix a = thinned(performance_in), b = thinned(behaviour_in);
  const int n = static_cast<int>(a.rows()), m = static_cast<int>(b.rows());
  if (n == 0 || m == 0) return out;

  // Accumulated cost inside the band, then the path back from the last cell.
  const DtwBand band = dtw_band(n, m, kExplainBand);
  constexpr float inf = std::numeric_limits<float>::infinity();
  std::vector<float> acc(static_cast<std::size_t>(n) * static_cast<std::size_t>(m), inf);
  const auto at = [&](int i, int j) -> float& { return acc[static_cast<std::size_t>(i) * m + j]; };
  for (int i = 0; i < n; ++i) {
    for (int j = band.lo[static_cast<std::size_t>(i)]; j <= band.hi[static_cast<std::size_t>(i)]; ++j) {
      const float cost = mean_distance(a, i, b, j);
      float best = 0;
      if (i > 0 || j > 0) {
        best = inf;
        if (i > 0) best = std::min(best, at(i - 1, j));
        if (j > 0) best = std::min(best, at(i, j - 1));
        if (i > 0 && j > 0) best = std::min(best, at(i - 1, j - 1));
      }
      at(i, j) = best + cost;
    }
  }
  std::array<double, kFeatureJointCount> sums{};
  int steps = 0;
  for (int i = n - 1, j = m - 1;;) {
    const auto d = joint_distances(a, i, b, j);
    for (int k = 0; k < kFeatureJointCount; ++k) sums[static_cast<std::size_t>(k)] += static_cast<double>(d[static_cast<std::size_t>(k)]);
    ++steps;
    if (i == 0 && j == 0) break;
    const float diagonal = i > 0 && j > 0 ? at(i - 1, j - 1) : inf;
    const float up = i > 0 ? at(i - 1, j) : inf;
    const float left = j > 0 ? at(i, j - 1) : inf;
    if (diagonal <= up && diagonal <= left) --i, --j;
    else if (up <= left) --i;
    else --j;
  }

  double total = 0;
  for (const double s : sums) total += s;
  out.mean_error_m = total / (static_cast<double>(steps) * kFeatureJointCount);
  const Eigen::VectorXf motion = auto_limb_weights(performance_histogram, 0.0f);
  for (int l = 0; l < kLimbCount; ++l) {
    const auto joints = limb_joints(static_cast<Limb>(l));
    double limb_sum = 0;
    for (const int k : joints) limb_sum += sums[static_cast<std::size_t>(k)];
    LimbMatch& limb = out.limbs[static_cast<std::size_t>(l)];
    limb.error_m = limb_sum / (static_cast<double>(steps) * static_cast<double>(joints.size()));
    // auto_limb_weights gives each of the limb's 3 coordinates the limb's weight (the cube
    // of its motion): its cube root is the motion relative to the most active limb.
    const int first = 3 * joints.front();
    limb.moved = motion.size() > first ? std::cbrt(std::clamp<double>(motion[first], 0.0, 1.0)) : 0.0;
  }
  return out;
}

int match_quality(double error_m) {
  if (!std::isfinite(error_m) || error_m < 0) return 0;
  return static_cast<int>(std::lround(100.0 * std::exp(-error_m / 0.15)));
}

}  // namespace ps
