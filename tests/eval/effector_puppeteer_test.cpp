// The effector puppeteer on real CMU behaviours: its limbs reach their targets,
// performances reproduce per seed, and each distortion is there as set.
#include <gtest/gtest.h>

#include <cmath>

#include "eval/limb_ik.hpp"
#include "eval/puppeteer_choice.hpp"
#include "io/motion_file.hpp"
#include "eval/puppeteer_target.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

TEST(LimbIk, HandsAndFeetLandOnReachableTargetsWhateverTheSwivel) {
  SeededRandom random(7);
  for (int k = 0; k < 200; ++k) {
    const Vec3 direction = Vec3(random.normal(), random.normal(), random.normal()).normalized();
    const double reach = random.uniform(0.2, 0.98) * 0.55;  // upper 0.3 + lower 0.25
    const Vec3 target = reach * direction;
    const ArmPose a = reach_arm(target, 0.3, 0.25, 0.0);
    const ArmPose b = reach_arm(target, 0.3, 0.25, 70.0);
    EXPECT_LT((arm_end(a, 0.3, 0.25) - target).norm(), 1e-6) << k;
    EXPECT_LT((arm_end(b, 0.3, 0.25) - target).norm(), 1e-6) << k;
    // The same hand, other joint angles: the swivel is the puppeteer's own.
    EXPECT_GT(std::abs(a.abd - b.abd) + std::abs(a.flex - b.flex) + std::abs(a.twist - b.twist), 5.0) << k;
    EXPECT_NEAR(a.elbow, b.elbow, 1e-9);
    // Legs: the puppet's hip cannot twist, so only feet in the knee's plane are
    // exact; a forward-bent knee (negative flex) is never chosen.
    const Vec3 foot = random.uniform(0.5, 0.95) * 0.58 *
                      Vec3(random.uniform(-0.15, 0.15), -1.0, random.uniform(-0.6, 1.0)).normalized();
    const LegPose leg = reach_leg(foot, 0.3, 0.28);
    EXPECT_LT((leg_end(leg, 0.3, 0.28) - foot).norm(), 1e-6) << k;
    EXPECT_GE(leg.knee, 0.0);
  }
  // Out of reach: the arm stretches towards it.
  const ArmPose far = reach_arm(Vec3(0, 0, 2), 0.3, 0.25, 0.0);
  EXPECT_LT(far.elbow, 15.0);  // stretched to 99.5% of its length
  EXPECT_GT(arm_end(far, 0.3, 0.25).normalized().z(), 0.999);
}

TEST(EffectorPuppeteer, RejectsBadSettings) {
  const Clip clip = test::boxing_target();
  auto s = EffectorPuppeteerSettings::for_level(PuppeteerLevel::careful);
  s.min_limbs = 0;
  auto performed = perform_effectors(clip, s, 1);
  ASSERT_FALSE(performed);
  EXPECT_EQ(performed.error().kind, ErrorKind::usage);
  EXPECT_NE(performed.error().describe().find("min_limbs"), std::string::npos);
  s = {};
  s.reach_min = 1.2, s.reach_max = 1.0;
  EXPECT_FALSE(s.validate());
  s = {};
  s.timing.speed_min = 0;
  EXPECT_FALSE(s.validate());
  s = {};
  s.timing.reorder_probability = -0.1;
  EXPECT_FALSE(s.validate());
  EXPECT_TRUE(EffectorPuppeteerSettings::for_level(PuppeteerLevel::novice).validate());

  EXPECT_FALSE(choose_puppeteer("nobody", ""));
  EXPECT_FALSE(choose_puppeteer("effectors", "expert"));
  auto angles_loose = choose_puppeteer("angles", "loose");
  ASSERT_FALSE(angles_loose);
  EXPECT_NE(angles_loose.error().describe().find("loose"), std::string::npos);
  auto angles = choose_puppeteer("angles", "", 0.25);
  ASSERT_TRUE(angles);
  EXPECT_EQ(angles->angles.partial_probability, 0.25);  // today's default puppeteer, --partial
  EXPECT_EQ(angles->label(), "angles");
  EXPECT_FALSE(choose_puppeteer("angles", "careful", 0.25));  // the level sets it
  EXPECT_FALSE(choose_puppeteer("effectors", "", 0.25));
  auto novice = choose_puppeteer("effectors", "novice");
  ASSERT_TRUE(novice);
  EXPECT_EQ(novice->label(), "effectors novice");
  EXPECT_EQ(novice->effectors.max_limbs, 2);
}

TEST(EffectorPuppeteer, DeterministicPerSeedAndAtTheDeviceRate) {
  const Clip clip = test::boxing_target();
  for (const auto level : {PuppeteerLevel::careful, PuppeteerLevel::novice, PuppeteerLevel::loose}) {
    const auto settings = EffectorPuppeteerSettings::for_level(level);
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      auto a = perform_effectors(clip, settings, seed);
      ASSERT_TRUE(a) << a.error().describe();
      ASSERT_TRUE(validate_take(a->performance.take));
      auto b = perform_effectors(clip, settings, seed);
      ASSERT_TRUE(b);
      EXPECT_EQ(format_take(a->performance.take), format_take(b->performance.take));
      const Take& take = a->performance.take;
      const double duration = take.times_s.back() - take.times_s.front();
      EXPECT_NEAR(duration, a->timing.duration_s(), 1.0 / 60.0);
      EXPECT_NEAR(take.samples() / duration, 60.0, 3.0);
      auto other = perform_effectors(clip, settings, seed + 100);
      ASSERT_TRUE(other);
      EXPECT_NE(format_take(a->performance.take), format_take(other->performance.take));
    }
  }
}

TEST(EffectorPuppeteer, StageIsUprightHandIsNot) {
  const Clip clip = test::boxing_target();
  auto settings = EffectorPuppeteerSettings::for_level(PuppeteerLevel::careful);
  settings.stage_probability = 1;
  auto stage = perform_effectors(clip, settings, 3);
  ASSERT_TRUE(stage);
  EXPECT_EQ(stage->performance.hold, PuppetHold::stage);
  for (const auto& pose : stage->performance.take.poses) EXPECT_GT(std::abs(pose.torso.w()), 1.0 - 1e-12);
  settings.stage_probability = 0;
  auto hand = perform_effectors(clip, settings, 3);
  ASSERT_TRUE(hand);
  EXPECT_EQ(hand->performance.hold, PuppetHold::hand);
  const auto& poses = hand->performance.take.poses;
  EXPECT_LT(std::abs(poses.front().torso.dot(poses[poses.size() / 2].torso)), 1.0 - 1e-4);
}

TEST(EffectorPuppeteer, NoviceMovesOneOrTwoLimbsCarefulAll) {
  const Clip clip = test::boxing_target();
  const auto novice = EffectorPuppeteerSettings::for_level(PuppeteerLevel::novice);
  int two = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    auto p = perform_effectors(clip, novice, seed);
    ASSERT_TRUE(p);
    const auto& moved = p->performance.moved_limbs;
    ASSERT_GE(moved.size(), 1u);
    ASSERT_LE(moved.size(), 2u);
    two += moved.size() == 2 ? 1 : 0;
    // Held limbs only carry pot noise; a boxer's moved limbs swing tens of degrees.
    constexpr int kFirst[] = {0, 4, 8, 11};
    for (int limb = 0; limb < kPuppetLimbCount; ++limb) {
      const bool is_moved = std::find(moved.begin(), moved.end(), limb) != moved.end();
      double spread = 0;
      for (int a = kFirst[limb]; a < kFirst[limb] + (limb < 2 ? 4 : 3); ++a) spread = std::max(spread, test::angle_variance(p->performance.take, a));
      if (is_moved) {
        EXPECT_GT(spread, 25.0) << seed << " " << limb;
      } else {
        EXPECT_LT(spread, 2.0) << seed << " " << limb;
      }
    }
  }
  EXPECT_GT(two, 0);
  EXPECT_LT(two, 12);
  auto careful = perform_effectors(clip, EffectorPuppeteerSettings::for_level(PuppeteerLevel::careful), 1);
  ASSERT_TRUE(careful);
  EXPECT_TRUE(careful->performance.moved_limbs.empty());
}

TEST(TimeStructure, LooseOrderRepeatsSkipsOrSwaps) {
  TimingSettings settings;
  settings.reorder_probability = 1;
  settings.max_holds = 0;
  settings.speed_min = settings.speed_max = 1;
  constexpr double kLength = 4.0;
  int seen[4] = {};
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    SeededRandom random(seed);
    const TimeStructure t = make_time_structure(kLength, settings, random);
    ASSERT_NE(t.reorder, Reorder::none);
    ++seen[static_cast<int>(t.reorder)];
    // How much of the target is played (not jumped over), at speed 1.
    double played = 0;
    for (const auto& p : t.pieces) played += p.blend ? 0 : std::abs(p.to_s - p.from_s);
    switch (t.reorder) {
      case Reorder::repeat:
        EXPECT_GT(played, 1.19 * kLength);
        EXPECT_LT(played, 1.41 * kLength);
        break;
      case Reorder::skip:
        EXPECT_GT(played, 0.69 * kLength);
        EXPECT_LT(played, 0.86 * kLength);
        break;
      case Reorder::swap:
        EXPECT_NEAR(played, kLength, 1e-9);
        EXPECT_GE(t.at(0).a_s, 0.4 * kLength);        // starts in the middle
        EXPECT_LE(t.at(t.duration_s()).a_s, 0.6 * kLength);  // ends there
        break;
      case Reorder::none:
        break;
    }
  }
  for (int r = 1; r < 4; ++r) EXPECT_GT(seen[r], 5);
  // Holds and false starts: the shown time stands still, or goes back.
  settings = {};
  settings.max_holds = 3;
  settings.max_false_starts = 2;
  int holds = 0, false_starts = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SeededRandom random(seed);
    const TimeStructure t = make_time_structure(kLength, settings, random);
    holds += t.holds, false_starts += t.false_starts;
    int still = 0, back = 0;
    for (const auto& p : t.pieces) {
      still += p.from_s == p.to_s ? 1 : 0;
      back += p.to_s < p.from_s ? 1 : 0;
    }
    EXPECT_EQ(still, t.holds);
    EXPECT_EQ(back, t.false_starts);
    EXPECT_GE(t.duration_s(), kLength / settings.speed_max);
  }
  EXPECT_GT(holds, 10);
  EXPECT_GT(false_starts, 5);
}

}  // namespace
}  // namespace ps
