// Rest-pose invariance: the same motion on rigs with other rest poses, bone axes, up
// axes and units (the staged CMU BVH re-expressed by features/rig_expression.hpp, the
// joints' world positions unchanged) gives the same features, and a take retargeted onto each the
// same features as onto the original.
#include <gtest/gtest.h>

#include <cmath>

#include "features/body_features.hpp"
#include "features/rig_expression.hpp"
#include "io/bvh.hpp"
#include "io/motion_file.hpp"
#include "puppet/retarget.hpp"
#include "puppet/standing_pose.hpp"
#include "skeleton/kinematics.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

constexpr double kPi = 3.14159265358979323846;

Quat about(const Vec3& axis, double degrees) {
  return Quat(Eigen::AngleAxisd(degrees * kPi / 180.0, axis.normalized()));
}

// Through a BVH file whose numbers are in metres times `units_per_m` / 100 centimetres
// (the writer writes centimetres): read back with the unit guessed.
Clip through_bvh_in(const Clip& clip, double units_per_m) {
  auto read = parse_bvh(format_bvh(scaled_lengths(clip, units_per_m / 100.0)), "rig.bvh");
  EXPECT_TRUE(read) << read.error().describe();
  return *read;
}

struct Rig {
  std::string name;
  Clip clip;
};

class RestPose : public ::testing::Test {
 protected:
  void SetUp() override {
    auto clip = read_motion(test::cmu("bvh-daz/02/02_01.bvh"));
    ASSERT_TRUE(clip) << clip.error().describe();
    original_ = slice(*clip, 0, std::min(clip->frames, 240)).value();
    const Skeleton& s = *original_.skeleton;

    // A-pose: arms and forearms turned 45 degrees down at rest.
    auto a_pose = a_pose_frames(s);
    ASSERT_TRUE(a_pose) << a_pose.error().describe();
    const Clip a_rig = with_joint_frames(original_, *a_pose);
    const auto before = s.rest_positions_m(), after = a_rig.skeleton->rest_positions_m();
    for (const auto& [from, to] : {std::pair{"lShldr", "lForeArm"}, {"lForeArm", "lHand"}, {"rShldr", "rForeArm"}, {"rForeArm", "rHand"}}) {
      const Vec3 was = before[*s.find(to)] - before[*s.find(from)], is = after[*s.find(to)] - after[*s.find(from)];
      EXPECT_NEAR(std::acos(was.normalized().dot(is.normalized())) * 180.0 / kPi, 45.0, 1e-6) << from;
      EXPECT_LT(is.normalized().y(), was.normalized().y() - 0.5) << from;
    }
    // Every bone along its own local +X (a game studio's rig), each twisted about it
    // by another angle: at rest the whole skeleton lies along one line.
    const std::vector<Quat> along_x = along_x_frames(s, 37.0);
    rigs_ = {
        {"A-pose", a_rig},
        {"bones along +X", with_joint_frames(original_, along_x)},
        {"Z-up", turned_world(original_, about(Vec3::UnitX(), 90.0))},
        {"centimetres", through_bvh_in(original_, 100.0)},
        {"inches", through_bvh_in(original_, 1.0 / 0.0254)},
        {"metres", through_bvh_in(original_, 1.0)},
        {"millimetres", through_bvh_in(original_, 1000.0)},
    };
  }
  Clip original_;
  std::vector<Rig> rigs_;
};

TEST_F(RestPose, ReExpressedRigsKeepTheJointPositions) {
  // The re-expressions themselves: the same world positions (Z-up: turned).
  const ClipPoses before = forward_kinematics(original_);
  for (const Rig& rig : rigs_) {
    if (rig.name == "Z-up") continue;
    const ClipPoses after = forward_kinematics(rig.clip);
    double worst = 0;
    for (std::size_t i = 0; i < before.positions_m.size(); ++i) {
      worst = std::max(worst, (before.positions_m[i] - after.positions_m[i]).norm());
    }
    EXPECT_LT(worst, 1e-4) << rig.name;
  }
}

TEST_F(RestPose, FeaturesDoNotDependOnRestPoseBoneAxesUpAxisOrUnit) {
  auto reference = FeatureExtractor::create(original_.skeleton);
  ASSERT_TRUE(reference);
  EXPECT_TRUE(reference->rest_stands());
  EXPECT_EQ(reference->rest_up(), Vec3::UnitY());
  const FeatureMatrix expected = reference->run(original_);
  for (const Rig& rig : rigs_) {
    SCOPED_TRACE(rig.name);
    auto extractor = FeatureExtractor::create(rig.clip.skeleton);
    ASSERT_TRUE(extractor) << extractor.error().message;
    const FeatureMatrix features = extractor->run(rig.clip);
    ASSERT_EQ(features.rows(), expected.rows());
    EXPECT_LT((features - expected).cwiseAbs().maxCoeff(), 1e-3f);  // 1 mm
  }
  auto flat = FeatureExtractor::create(rigs_[1].clip.skeleton);
  EXPECT_FALSE(flat->rest_stands());  // its up comes from the motion
  EXPECT_EQ(flat->clip_up(rigs_[1].clip), Vec3::UnitY());
  EXPECT_EQ(FeatureExtractor::create(rigs_[2].clip.skeleton)->rest_up(), Vec3::UnitZ());
}

// A take (fitted to the original's motion) retargeted onto each rig gives the features
// it gives on the original. The rig whose bones lie along +X has a rest pose that does
// not stand (a straight line), so its torso comes from its motion (standing_pose): the
// take on it gives what it gives on the original with the torso of the same frame.
TEST_F(RestPose, ATakeRetargetedOntoEachRigGivesTheSameFeatures) {
  auto take = take_from_human_clip(original_);
  ASSERT_TRUE(take) << take.error().describe();
  auto onto = [&](const Clip& rig, std::span<const Quat> torso_pose) -> FeatureMatrix {
    auto retargeter = Retargeter::create(rig.skeleton, nullptr, torso_pose);
    EXPECT_TRUE(retargeter) << retargeter.error().describe();
    auto poses = resample_take(*take, 60.0);
    EXPECT_TRUE(poses);
    auto clip = retargeter->clip(*poses, 60.0);
    EXPECT_TRUE(clip) << clip.error().describe();
    return FeatureExtractor::create(rig.skeleton)->run(*clip);
  };
  // Rigs whose rest pose stands keep it (CMU's retargeting is unchanged).
  for (const Rig& rig : rigs_) {
    const auto torso_pose = torso_pose_for(rig.clip);
    ASSERT_TRUE(torso_pose);
    EXPECT_EQ(torso_pose->empty(), rig.name != "bones along +X") << rig.name;
  }
  ASSERT_TRUE(torso_pose_for(original_)->empty());
  const FeatureMatrix expected = onto(original_, {});
  const FeatureMatrix standing = onto(original_, *standing_pose(original_));
  for (const Rig& rig : rigs_) {
    SCOPED_TRACE(rig.name);
    const auto torso_pose = torso_pose_for(rig.clip);
    const FeatureMatrix features = onto(rig.clip, *torso_pose);
    const FeatureMatrix& reference = torso_pose->empty() ? expected : standing;
    ASSERT_EQ(features.rows(), reference.rows());
    EXPECT_LT((features - reference).cwiseAbs().maxCoeff(), 1e-3f);
    // retarget() and the index take the same torso: the +X rig's standing torso is
    // not its straight-line rest pose.
    if (!torso_pose->empty()) {
      EXPECT_GT((onto(rig.clip, {}) - reference).cwiseAbs().maxCoeff(), 0.05f);
    }
  }
  // How far the clip's standing torso is from the original's rest torso (a figure for
  // docs/formats.md; the two are different poses, not a tolerance).
  std::printf("standing torso vs rest torso: features differ by up to %.1f mm\n",
              1000.0 * static_cast<double>((standing - expected).cwiseAbs().maxCoeff()));
  // The fit is rest-pose invariant too: the Z-up rig's clip fits the same take.
  auto z_up_take = take_from_human_clip(rigs_[2].clip);
  ASSERT_TRUE(z_up_take) << z_up_take.error().describe();
  double worst = 0;
  for (std::size_t f = 0; f < take->poses.size(); ++f) {
    for (int k = 0; k < kPuppetAngleCount; ++k) {
      worst = std::max(worst, std::abs(puppet_angle(take->poses[f], k) - puppet_angle(z_up_take->poses[f], k)));
    }
  }
  EXPECT_LT(worst, 0.5);  // degrees

  // And the +X rig's clip fits the take the original fits with the same standing torso.
  auto along_x_take = take_from_human_clip(rigs_[1].clip);
  ASSERT_TRUE(along_x_take) << along_x_take.error().describe();
  auto standing_fit = Retargeter::create(original_.skeleton, nullptr, *standing_pose(original_))->fit(original_);
  ASSERT_TRUE(standing_fit) << standing_fit.error().describe();
  worst = 0;
  for (std::size_t f = 0; f < standing_fit->poses.size(); ++f) {
    for (int k = 0; k < kPuppetAngleCount; ++k) {
      worst = std::max(worst, std::abs(puppet_angle(standing_fit->poses[f], k) - puppet_angle(along_x_take->poses[f], k)));
    }
  }
  EXPECT_LT(worst, 0.5);  // degrees
}

}  // namespace
}  // namespace ps
