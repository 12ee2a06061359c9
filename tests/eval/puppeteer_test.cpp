// The simulated puppeteer on real CMU behaviours: valid takes, determinism, and each
// distortion doing what it claims.
#include <gtest/gtest.h>

#include <cmath>

#include "eval/puppeteer.hpp"
#include "io/motion_file.hpp"
#include "eval/puppeteer_target.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

TEST(Puppeteer, RejectsBadSettings) {
  PuppeteerSettings s;
  s.partial_probability = 1.5;
  EXPECT_FALSE(s.validate());
  s = {};
  s.hand_probability = 0.8;
  s.stage_probability = 0.4;
  EXPECT_FALSE(s.validate());
  s = {};
  s.time_scale_min = 2;
  s.time_scale_max = 1;
  EXPECT_FALSE(s.validate());
  s = {};
  s.jitter = 0.6;
  const auto performed = perform(test::boxing_target(), s, 1);
  ASSERT_FALSE(performed);
  EXPECT_EQ(performed.error().kind, ErrorKind::usage);
  EXPECT_NE(performed.error().describe().find("jitter"), std::string::npos);
}

TEST(Puppeteer, PerformancesAreValidTakesAndDeterministic) {
  const Clip clip = test::boxing_target();
  const PuppeteerSettings settings;
  int holds[kPuppetHoldCount] = {};
  int partial = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    auto a = perform(clip, settings, seed);
    ASSERT_TRUE(a) << a.error().describe();
    ASSERT_TRUE(validate_take(a->take));
    EXPECT_GE(a->time_scale, settings.time_scale_min);
    EXPECT_LE(a->time_scale, settings.time_scale_max);
    const double duration = a->take.times_s.back() - a->take.times_s.front();
    // 3 s performed at 0.75 to 1.35 times, up to 10% trimmed at each end.
    EXPECT_GT(duration, 3.0 * 0.8 * settings.time_scale_min - 0.05);
    EXPECT_LT(duration, 3.0 * settings.time_scale_max + 0.05);
    // Roughly 60 Hz with 2% dropped.
    EXPECT_NEAR(a->take.samples() / duration, 60.0, 4.0);
    ++holds[static_cast<int>(a->hold)];
    partial += a->moved_limbs.empty() ? 0 : 1;
    auto b = perform(clip, settings, seed);
    ASSERT_TRUE(b);
    ASSERT_EQ(a->take.samples(), b->take.samples());
    EXPECT_EQ(format_take(a->take), format_take(b->take));
  }
  for (int count : holds) EXPECT_GT(count, 3);
  EXPECT_GT(partial, 8);
  EXPECT_LT(partial, 32);
  auto other = perform(clip, settings, 41);
  auto first = perform(clip, settings, 1);
  EXPECT_NE(format_take(other->take), format_take(first->take));
}

TEST(Puppeteer, HeldLimbsStayStillAndTheStageKeepsTheTorsoUpright) {
  const Clip clip = test::boxing_target();
  PuppeteerSettings settings;
  settings.partial_probability = 1;
  settings.hand_probability = 0;
  settings.stage_probability = 1;
  auto performed = perform(clip, settings, 7);
  ASSERT_TRUE(performed);
  ASSERT_FALSE(performed->moved_limbs.empty());
  // Flexion angles of each limb: shoulders' abd and flex, hips' flex and abd.
  const int angles[kPuppetLimbCount][2] = {{0, 1}, {4, 5}, {8, 9}, {11, 12}};
  for (int limb = 0; limb < kPuppetLimbCount; ++limb) {
    const double v = test::angle_variance(performed->take, angles[limb][0]) +
                     test::angle_variance(performed->take, angles[limb][1]);
    const auto& moved = performed->moved_limbs;
    if (std::find(moved.begin(), moved.end(), limb) != moved.end()) {
      EXPECT_GT(v, 20.0) << puppet_limb_name(limb);
    } else {
      // Held: only pot noise (0.7 degrees std per angle) remains.
      EXPECT_LT(v, 3.0) << puppet_limb_name(limb);
    }
  }
  for (const auto& pose : performed->take.poses) {
    // Upright up to the sensor's noise (1 degree std).
    EXPECT_GT((pose.torso * Vec3::UnitY()).y(), std::cos(5.0 * M_PI / 180.0));
  }
}

TEST(Puppeteer, AnglesStayInThePuppetsRange) {
  const Clip clip = test::boxing_target();
  PuppeteerSettings settings;
  settings.pot_noise_deg = 0;
  settings.calibration_offset_deg = 0;
  settings.calibration_gain = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    auto performed = perform(clip, settings, seed);
    ASSERT_TRUE(performed);
    for (const auto& pose : performed->take.poses) {
      EXPECT_GE(pose.l_elbow_flex, 0.0);
      EXPECT_LE(pose.l_elbow_flex, 140.0 + 1e-9);
      EXPECT_LE(std::abs(pose.r_shoulder_twist), 80.0 + 1e-9);
      EXPECT_GE(pose.r_knee_flex, 0.0);
      EXPECT_LE(pose.l_hip_abd, 60.0 + 1e-9);
    }
  }
}

}  // namespace
}  // namespace ps
