// Retargeting takes onto real CMU skeletons (ASF subject 14, cgspeed BVH subject 13):
// errors first, then resampling, the T-pose mapping, torso pitch versus heading, and
// the fit of puppet angles to real human clips.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "features/body_features.hpp"
#include "io/motion_file.hpp"
#include "puppet/retarget.hpp"
#include "puppet_test_util.hpp"
#include "support/cmu_clip.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

using FJ = FeatureJoint;

Vec3 feature(const FeatureMatrix& m, int row, FJ joint) {
  const int k = 3 * static_cast<int>(joint);
  return Vec3(m(row, k), m(row, k + 1), m(row, k + 2));
}

FeatureMatrix features_of(const Clip& clip) {
  auto extractor = FeatureExtractor::create(clip.skeleton);
  EXPECT_TRUE(extractor);
  return extractor ? extractor->run(clip) : FeatureMatrix();
}

// A smooth, busy take: every angle a different sine, the torso tumbling slowly.
PuppetPose wavy_pose(double t) {
  PuppetPose pose;
  pose.torso = (axis_rotation(Axis::y, 0.7 * t) * axis_rotation(Axis::x, 0.4 * std::sin(t)) *
                axis_rotation(Axis::z, 0.3 * std::cos(1.3 * t)));
  for (int k = 0; k < kPuppetAngleCount; ++k) {
    puppet_angle(pose, k) = 60.0 * std::sin(1.1 * t + 0.7 * k) + 10.0 * k;
  }
  return pose;
}

Take wavy_take(int samples, double rate_hz) {
  Take take;
  for (int i = 0; i < samples; ++i) {
    take.times_s.push_back(i / rate_hz);
    take.poses.push_back(wavy_pose(i / rate_hz));
  }
  return take;
}

struct Human {
  const char* file;
};
class RetargetHuman : public ::testing::TestWithParam<Human> {
 protected:
  void SetUp() override {
    human_ = test::load_cmu(GetParam().file);
    ASSERT_GT(human_.frames, 0);
  }
  FeatureMatrix retargeted(const Take& take, double fps = 60.0) {
    auto clip = retarget(take, human_.skeleton, fps);
    EXPECT_TRUE(clip) << clip.error().describe();
    return clip ? features_of(*clip) : FeatureMatrix();
  }
  Clip human_;
};

TEST(RetargetErrors, BadFrameRatesTakesAndSkeletons) {
  const Take good = test::constant_take(PuppetPose{});
  const auto puppet = puppet_skeleton();
  for (const double fps : {0.0, -60.0, std::nan(""), 1e9}) {
    auto clip = retarget(good, puppet, fps);
    ASSERT_FALSE(clip) << fps;
    EXPECT_EQ(clip.error().kind, ErrorKind::usage);
  }
  Take one = good;
  one.times_s.pop_back(), one.poses.pop_back();
  EXPECT_FALSE(retarget(one, puppet, 60.0));
  Take backwards = good;
  backwards.times_s = {1.0, 0.5};
  EXPECT_FALSE(retarget(backwards, puppet, 60.0));
  Take endless = good;
  endless.times_s = {0.0, 1e7};  // 19 years: refused, not allocated
  auto clip = retarget(endless, puppet, 60.0);
  ASSERT_FALSE(clip);
  EXPECT_NE(clip.error().message.find("more than"), std::string::npos);
  EXPECT_FALSE(retarget(good, nullptr, 60.0));
  // A skeleton without arms cannot take a puppet pose.
  RawSkeleton raw;
  const int hips = raw.add("Hips", -1, Vec3::Zero());
  raw.add("Head", hips, Vec3(0, 0.5, 0));
  auto armless = Skeleton::build(raw);
  ASSERT_TRUE(armless);
  EXPECT_FALSE(retarget(good, std::make_shared<const Skeleton>(std::move(*armless)), 60.0));
}

TEST(Resample, InterpolatesBetweenIrregularSamplesByTime) {
  Take take;
  PuppetPose a, b;
  b.l_elbow_flex = 90.0;
  b.torso = axis_rotation(Axis::y, kPi / 2);
  take.times_s = {2.0, 3.0};
  take.poses = {a, b};
  auto poses = resample_take(take, 10.0);
  ASSERT_TRUE(poses) << poses.error().describe();
  ASSERT_EQ(poses->size(), 11u);
  EXPECT_NEAR((*poses)[5].l_elbow_flex, 45.0, 1e-9);
  EXPECT_NEAR((*poses)[10].l_elbow_flex, 90.0, 1e-9);
  EXPECT_NEAR((*poses)[5].torso.angularDistance(axis_rotation(Axis::y, kPi / 4)), 0.0, 1e-9);
  // The shorter arc even when the second quaternion has the other sign.
  take.poses[1].torso.coeffs() *= -1.0;
  poses = resample_take(take, 10.0);
  ASSERT_TRUE(poses);
  EXPECT_NEAR((*poses)[5].torso.angularDistance(axis_rotation(Axis::y, kPi / 4)), 0.0, 1e-9);
  // A take sampled at the clip's rate keeps every sample exactly.
  const Take wavy = wavy_take(61, 60.0);
  poses = resample_take(wavy, 60.0);
  ASSERT_TRUE(poses);
  ASSERT_EQ(poses->size(), 61u);
  for (int i = 0; i < 61; ++i) EXPECT_NEAR((*poses)[i].r_knee_flex, wavy.poses[i].r_knee_flex, 1e-9);
}

TEST_P(RetargetHuman, ZeroTakeGivesATPose) {
  const FeatureMatrix f = retargeted(test::constant_take(PuppetPose{}));
  ASSERT_EQ(f.rows(), 2);
  for (const auto& [shoulder, elbow, hand, sign] :
       {std::tuple{FJ::left_shoulder, FJ::left_elbow, FJ::left_hand, 1.0},
        std::tuple{FJ::right_shoulder, FJ::right_elbow, FJ::right_hand, -1.0}}) {
    const Vec3 s = feature(f, 0, shoulder), e = feature(f, 0, elbow), h = feature(f, 0, hand);
    EXPECT_NEAR(h.y(), s.y(), 1e-5);  // level with the shoulder
    EXPECT_NEAR(h.z(), s.z(), 1e-5);
    EXPECT_NEAR(e.y(), s.y(), 1e-5);
    EXPECT_GT(sign * (h.x() - s.x()), 0.4);  // arm outstretched to its own side
    EXPECT_GT(sign * s.x(), 0.1);
  }
  for (const auto& [hip, knee, foot] : {std::tuple{FJ::left_hip, FJ::left_knee, FJ::left_foot},
                                       std::tuple{FJ::right_hip, FJ::right_knee, FJ::right_foot}}) {
    const Vec3 p = feature(f, 0, hip), k = feature(f, 0, knee), a = feature(f, 0, foot);
    EXPECT_LT(a.y(), p.y() - 0.6);  // straight down
    EXPECT_NEAR(a.x(), p.x(), 1e-5);
    EXPECT_NEAR(a.z(), p.z(), 1e-5);
    EXPECT_NEAR(k.x(), p.x(), 1e-5);
  }
  EXPECT_GT(feature(f, 0, FJ::head).y(), feature(f, 0, FJ::neck).y());
}

TEST_P(RetargetHuman, ArmsDownHangBesideTheHips) {
  PuppetPose pose;
  pose.l_shoulder_abd = pose.r_shoulder_abd = -90.0;
  const FeatureMatrix f = retargeted(test::constant_take(pose));
  for (const auto& [shoulder, hand] : {std::pair{FJ::left_shoulder, FJ::left_hand},
                                      std::pair{FJ::right_shoulder, FJ::right_hand}}) {
    const Vec3 s = feature(f, 0, shoulder), h = feature(f, 0, hand);
    EXPECT_LT(h.y(), s.y() - 0.4);
    EXPECT_NEAR(h.x(), s.x(), 1e-5);
    EXPECT_NEAR(h.z(), s.z(), 1e-5);
    EXPECT_LT(std::abs(h.y() - feature(f, 0, FJ::left_hip).y()), 0.25);  // about hip height
  }
}

TEST_P(RetargetHuman, PitchingTheTorsoForwardPutsTheHeadInFront) {
  PuppetPose pose;
  pose.torso = axis_rotation(Axis::x, kPi / 2);
  auto clip = retarget(test::constant_take(pose), human_.skeleton, 60.0);
  ASSERT_TRUE(clip) << clip.error().describe();
  const auto poses = forward_kinematics(*clip);
  auto map = map_feature_joints(*human_.skeleton);
  ASSERT_TRUE(map);
  const Vec3 root = poses.position(0, map->root);
  const Vec3 head = poses.position(0, map->joints[static_cast<int>(FJ::head)]);
  EXPECT_LT(root.norm(), 1e-9);  // the root stays at the origin
  EXPECT_GT(head.z() - root.z(), 0.4);
  EXPECT_LT(std::abs(head.y() - root.y()), 0.15);
  // Body-centred features see the pitch too (unlike a heading).
  const FeatureMatrix upright = retargeted(test::constant_take(PuppetPose{}));
  const FeatureMatrix pitched = features_of(*clip);
  EXPECT_GT((feature(pitched, 0, FJ::head) - feature(upright, 0, FJ::head)).norm(), 0.3);
}

TEST_P(RetargetHuman, HeadingDoesNotChangeTheFeatures) {
  const Take take = wavy_take(90, 60.0);
  Take turned = take;
  for (PuppetPose& p : turned.poses) p.torso = axis_rotation(Axis::y, 2.1) * p.torso;
  const FeatureMatrix a = retargeted(take), b = retargeted(turned);
  ASSERT_EQ(a.rows(), b.rows());
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-5);
}

TEST_P(RetargetHuman, DroppedAndIrregularSamplesResampleByTime) {
  const Take full = wavy_take(121, 60.0);
  Take sparse;
  std::mt19937 random(11);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  for (int i = 0; i < full.samples(); ++i) {
    if (i % 7 == 3) continue;  // dropped samples
    const double t = i == 0 || i == full.samples() - 1 ? full.times_s[i] : (i + jitter(random)) / 60.0;
    sparse.times_s.push_back(t);
    sparse.poses.push_back(wavy_pose(t));  // what the puppet reported at that time
  }
  const FeatureMatrix a = retargeted(full), b = retargeted(sparse);
  ASSERT_EQ(a.rows(), 121);
  ASSERT_EQ(b.rows(), 121);
  // Interpolation error only: angles move less than 1.2 degrees per sample.
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT((a - b).cwiseAbs().mean(), 0.001);
}

// Fitting puppet angles to a retargeted take gives back the same limb positions:
// the fit inverts the retargeting wherever the model can represent the pose.
TEST_P(RetargetHuman, FitInvertsRetargeting) {
  const Take take = wavy_take(60, 60.0);
  auto clip = retarget(take, human_.skeleton, 60.0);
  ASSERT_TRUE(clip);
  auto fitted = take_from_human_clip(*clip);
  ASSERT_TRUE(fitted) << fitted.error().describe();
  ASSERT_EQ(fitted->samples(), 60);
  auto again = retarget(*fitted, human_.skeleton, 60.0);
  ASSERT_TRUE(again);
  const FeatureMatrix a = features_of(*clip), b = features_of(*again);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-5);
}

struct FitError {
  double mean = 0, p95 = 0, worst = 0;
};

// Distances between the human's and the retargeted fit's feature joints.
FitError fit_error(const FeatureMatrix& h, const FeatureMatrix& p, const std::vector<FJ>& joints) {
  std::vector<double> errors;
  double sum = 0;
  for (int f = 0; f < h.rows(); ++f) {
    for (const FJ j : joints) {
      errors.push_back((feature(h, f, j) - feature(p, f, j)).norm());
      sum += errors.back();
    }
  }
  std::sort(errors.begin(), errors.end());
  return {sum / static_cast<double>(errors.size()), errors[errors.size() * 95 / 100], errors.back()};
}

// On real human motion, the fit reproduces elbows, hands, knees and feet within a
// few centimetres (the puppet's torso is rigid and its hips cannot twist). Every
// option is measured and printed; the defaults must meet the bounds, the rigid
// torso must beat the root's for the arms and the leg refinement the direct fit.
TEST_P(RetargetHuman, FitReproducesRealHumanLimbs) {
  const FeatureMatrix h = features_of(human_);
  const std::vector<FJ> arms{FJ::left_elbow, FJ::right_elbow, FJ::left_hand, FJ::right_hand};
  const std::vector<FJ> legs{FJ::left_knee, FJ::right_knee, FJ::left_foot, FJ::right_foot};
  FitError best_arms, best_legs, plain_arms, direct_legs;
  for (const bool rigid : {true, false}) {
    for (const bool refine : {true, false}) {
      FitOptions options;
      options.torso = rigid ? FitOptions::Torso::rigid : FitOptions::Torso::root;
      options.refine_legs = refine;
      auto fitted = take_from_human_clip(human_, nullptr, options);
      ASSERT_TRUE(fitted) << fitted.error().describe();
      ASSERT_EQ(fitted->samples(), human_.frames);
      auto clip = retarget(*fitted, human_.skeleton, human_.fps);
      ASSERT_TRUE(clip) << clip.error().describe();
      ASSERT_EQ(clip->frames, human_.frames);
      const FeatureMatrix p = features_of(*clip);
      const FitError a = fit_error(h, p, arms), l = fit_error(h, p, legs);
      std::printf("[ fit      ] %s, torso %s, legs %s: arms mean %.1f / 95%% %.1f / max %.1f cm, "
                  "legs mean %.1f / 95%% %.1f / max %.1f cm (%d frames)\n",
                  GetParam().file, rigid ? "rigid" : "root ", refine ? "refined" : "direct ",
                  100 * a.mean, 100 * a.p95, 100 * a.worst, 100 * l.mean, 100 * l.p95, 100 * l.worst,
                  static_cast<int>(h.rows()));
      if (rigid && refine) best_arms = a, best_legs = l;
      if (!rigid && !refine) plain_arms = a;
      if (rigid && !refine) direct_legs = l;
    }
  }
  // 14_06 (stretching, jumping jacks) bends the spine a lot, which a rigid torso
  // cannot follow: measured arms 5.9 / 17.9 cm (mean / 95%), legs 3.3 / 7.7 cm;
  // 13_11: arms 0.6 / 1.4 cm, legs 1.7 / 4.8 cm.
  EXPECT_LT(best_arms.mean, 0.07);
  EXPECT_LT(best_arms.p95, 0.20);
  EXPECT_LT(best_legs.mean, 0.04);
  EXPECT_LT(best_legs.p95, 0.09);
  EXPECT_LT(best_arms.mean, plain_arms.mean);  // the rigid torso helps the arms
  EXPECT_LT(best_legs.mean, direct_legs.mean);  // the refinement helps the legs
}

INSTANTIATE_TEST_SUITE_P(Cmu, RetargetHuman,
                         ::testing::Values(Human{"asf-amc/14/14_06.amc"}, Human{"bvh-daz/13/13_11.bvh"}),
                         [](const auto& param) { return param.index == 0 ? std::string("Asf14") : std::string("Bvh13"); });

}  // namespace
}  // namespace ps
