// The page's explanation of a match (retrieval/explain.hpp) on real CMU windows: a
// window against itself is a perfect match, against itself played slower it is still
// close (the alignment takes up the timing), against another activity it is far; the
// per-limb errors average to the whole, and "moved" follows the limbs that move.
#include <gtest/gtest.h>

#include <algorithm>

#include "features/velocity_histogram.hpp"
#include "retrieval/explain.hpp"
#include "windows.hpp"

namespace ps {
namespace {

// Every frame shown twice: the same motion at half the speed.
FeatureMatrix slowed(const FeatureMatrix& x) {
  FeatureMatrix out(2 * x.rows(), x.cols());
  for (Eigen::Index r = 0; r < x.rows(); ++r) out.row(2 * r) = out.row(2 * r + 1) = x.row(r);
  return out;
}

TEST(ExplainMatch, SelfSlowerAndOtherOnRealWindows) {
  const auto& windows = test::real_windows();
  ASSERT_GE(windows.size(), 30u) << "real CMU clips missing under " << test::data_dir();
  int closer = 0, pairs = 0;
  for (std::size_t w = 0; w < windows.size(); w += 3) {
    const FeatureMatrix& x = windows[w];
    const Eigen::VectorXf histogram = joint_velocity_histogram(x);
    const MatchExplanation self = explain_match(x, x, histogram);
    EXPECT_NEAR(self.mean_error_m, 0.0, 1e-6);
    EXPECT_EQ(match_quality(self.mean_error_m), 100);
    const MatchExplanation slow = explain_match(slowed(x), x, joint_velocity_histogram(slowed(x)));
    EXPECT_NEAR(slow.mean_error_m, 0.0, 1e-6) << "the alignment takes up the timing";
    // A window of another clip (the windows come ten clips apart in turn).
    const FeatureMatrix& other = windows[(w + windows.size() / 2) % windows.size()];
    const MatchExplanation far = explain_match(x, other, histogram);
    EXPECT_GT(far.mean_error_m, 0.02);
    EXPECT_LT(match_quality(far.mean_error_m), 100);
    closer += far.mean_error_m > self.mean_error_m;
    ++pairs;
    // The limbs' errors, weighted by their joints (3, 3, 3, 3, 2 of 14), are the whole.
    double weighted = 0;
    for (int l = 0; l < kLimbCount; ++l) {
      weighted += far.limbs[static_cast<std::size_t>(l)].error_m * (l == static_cast<int>(Limb::torso) ? 2 : 3);
    }
    EXPECT_NEAR(weighted / kFeatureJointCount, far.mean_error_m, 1e-6);
    const auto most = std::max_element(far.limbs.begin(), far.limbs.end(),
                                       [](const LimbMatch& a, const LimbMatch& b) { return a.moved < b.moved; });
    EXPECT_NEAR(most->moved, 1.0, 1e-6) << "the most active limb moved 1 relative to itself";
  }
  EXPECT_EQ(closer, pairs);
}

TEST(ExplainMatch, MovedFollowsTheMovingLimb) {
  const FeatureMatrix& x = test::real_windows().at(0);
  // Only the left hand moves (a wave of 20 cm); every other joint holds frame 0's place.
  FeatureMatrix wave = x.row(0).replicate(x.rows(), 1);
  const int hand = 3 * static_cast<int>(FeatureJoint::left_hand);
  for (Eigen::Index r = 0; r < wave.rows(); ++r) wave(r, hand + 1) += 0.2f * std::sin(0.3f * static_cast<float>(r));
  const MatchExplanation why = explain_match(wave, x, joint_velocity_histogram(wave));
  EXPECT_NEAR(why.limbs[static_cast<std::size_t>(Limb::left_arm)].moved, 1.0, 1e-6);
  for (const Limb still : {Limb::right_arm, Limb::left_leg, Limb::right_leg, Limb::torso}) {
    EXPECT_LT(why.limbs[static_cast<std::size_t>(still)].moved, 0.05) << limb_name(still);
  }
}

TEST(ExplainMatch, QualityIsPlain) {
  EXPECT_EQ(match_quality(0.0), 100);
  EXPECT_EQ(match_quality(0.15 * std::log(2.0)), 50);
  EXPECT_EQ(match_quality(-1.0), 0);
  EXPECT_EQ(match_quality(std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_GT(match_quality(0.05), match_quality(0.10));
}

}  // namespace
}  // namespace ps
