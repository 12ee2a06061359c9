// Body-centred features on real CMU clips: shape, meaning of the axes, and
// invariance to turning and moving the whole clip.
#include <gtest/gtest.h>

#include <random>

#include "features/body_features.hpp"
#include "io/motion_file.hpp"
#include "support/cmu_clip.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

// The whole clip turned by `angle` about the vertical axis through the origin and
// then moved by `shift`.
Clip turned_and_moved(const Clip& clip, double angle, const Vec3& shift) {
  Clip out = clip;
  const Quat turn = axis_rotation(Axis::y, angle);
  const auto joints = static_cast<std::size_t>(clip.joint_count());
  const auto moved = clip.translated_joints.size();
  for (int f = 0; f < clip.frames; ++f) {
    Quat& root = out.rotations[static_cast<std::size_t>(f) * joints];
    root = turn * root;
    Vec3& position = out.translations[static_cast<std::size_t>(f) * moved];
    position = turn * position + shift;
  }
  return out;
}

TEST(BodyFeatures, AxesMeanLeftUpForwardOnAStandingPose) {
  const Clip clip = test::load_cmu("asf-amc/14/14_06.amc");
  ASSERT_GT(clip.frames, 0);
  const auto extractor = FeatureExtractor::create(clip.skeleton);
  ASSERT_TRUE(extractor) << extractor.error().message;
  EXPECT_NEAR((extractor->rest_forward() - Vec3::UnitZ()).norm(), 0.0, 0.05);
  const FeatureMatrix features = extractor->run(clip);
  ASSERT_EQ(features.rows(), clip.frames);
  ASSERT_EQ(features.cols(), kFeatureDims);
  auto at = [&](int frame, FeatureJoint joint, int axis) {
    return features(frame, 3 * static_cast<int>(joint) + axis);
  };
  // Frame 0 of 14_06 is an upright stance.
  EXPECT_GT(at(0, FeatureJoint::left_shoulder, 0), 0.1f);
  EXPECT_LT(at(0, FeatureJoint::right_shoulder, 0), -0.1f);
  EXPECT_GT(at(0, FeatureJoint::left_hip, 0), 0.03f);
  EXPECT_LT(at(0, FeatureJoint::right_hip, 0), -0.03f);
  EXPECT_GT(at(0, FeatureJoint::head, 1), at(0, FeatureJoint::neck, 1));
  EXPECT_GT(at(0, FeatureJoint::neck, 1), 0.3f);
  EXPECT_LT(at(0, FeatureJoint::left_foot, 1), -0.6f);
  EXPECT_LT(at(0, FeatureJoint::right_foot, 1), -0.6f);
  // Shoulders are level with each other and about a body-width apart.
  const float width = at(0, FeatureJoint::left_shoulder, 0) - at(0, FeatureJoint::right_shoulder, 0);
  EXPECT_GT(width, 0.25f);
  EXPECT_LT(width, 0.6f);
  EXPECT_TRUE(features.allFinite());
}

TEST(BodyFeatures, UnchangedByTurningAndMovingTheWholeClip) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  std::uniform_real_distribution<double> shift(-5.0, 5.0);
  for (const char* file : {"asf-amc/14/14_06.amc", "asf-amc/49/49_04.amc", "asf-amc/16/16_02.amc",
                           "bvh-daz/13/13_11.bvh", "bvh-daz/07/07_05.bvh"}) {
    const Clip clip = test::load_cmu(file);
    ASSERT_GT(clip.frames, 0) << file;
    const auto extractor = FeatureExtractor::create(clip.skeleton);
    ASSERT_TRUE(extractor) << file << ": " << extractor.error().message;
    const FeatureMatrix original = extractor->run(clip);
    for (int trial = 0; trial < 3; ++trial) {
      const Clip other =
          turned_and_moved(clip, angle(rng), Vec3(shift(rng), shift(rng), shift(rng)));
      const FeatureMatrix features = extractor->run(other);
      const float worst = (features - original).cwiseAbs().maxCoeff();
      EXPECT_LT(worst, 1e-5f) << file << " trial " << trial;
    }
  }
}

TEST(BodyFeatures, RunOnARangeMatchesTheWholeClip) {
  const Clip clip = test::load_cmu("asf-amc/02/02_01.amc");
  const auto extractor = FeatureExtractor::create(clip.skeleton);
  ASSERT_TRUE(extractor);
  const FeatureMatrix all = extractor->run(clip);
  FeatureMatrix part(50, kFeatureDims);
  extractor->run(clip, 100, part);
  EXPECT_EQ((part - all.middleRows(100, 50)).cwiseAbs().maxCoeff(), 0.0f);
}

TEST(BodyFeatures, HeadingFallbackKeepsInvarianceUpsideDown) {
  // A pose with the root's forward axis pointing straight down (lying face down):
  // the frame still depends only on heading.
  const Clip base = test::load_cmu("asf-amc/02/02_01.amc");
  Clip clip = *slice(base, 0, 1);
  clip.rotations[0] = axis_rotation(Axis::x, kPi / 2) * clip.rotations[0];
  const auto extractor = FeatureExtractor::create(clip.skeleton);
  ASSERT_TRUE(extractor);
  const FeatureMatrix a = extractor->run(clip);
  const FeatureMatrix b = extractor->run(turned_and_moved(clip, 1.0, Vec3(1, 2, 3)));
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-5f);
}

}  // namespace
}  // namespace ps
