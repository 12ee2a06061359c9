// Rest-pose invariance: the same motion on rigs with other rest poses, bone axes, up
// axes and units (the staged CMU BVH re-expressed inside the test, the joints' world
// positions unchanged) gives the same features, and a take retargeted onto each the
// same features as onto the original.
#include <gtest/gtest.h>

#include <cmath>

#include "features/body_features.hpp"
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

// The clip re-expressed with each joint's frame turned by change[j] (W'_j = W_j C_j):
// offsets o'_j = C_parent^-1 o_j, rotations q'_j = C_parent^-1 q_j C_j. World positions
// are unchanged; the rest pose (every rotation the identity) is another.
Clip with_bone_frames(const Clip& clip, const std::vector<Quat>& change) {
  const Skeleton& s = *clip.skeleton;
  auto parent_change = [&](int j) { return s.parent(j) < 0 ? Quat::Identity() : change[s.parent(j)]; };
  RawSkeleton raw;
  raw.name = s.name();
  for (int j = 0; j < s.size(); ++j) {
    raw.add(s.joint_name(j), s.parent(j), parent_change(j).conjugate() * s.offset_m(j), s.is_end_site(j));
  }
  Clip out = clip;
  out.skeleton = std::make_shared<const Skeleton>(Skeleton::build(raw).value());
  const int n = s.size();
  for (int f = 0; f < clip.frames; ++f) {
    for (int j = 0; j < n; ++j) {
      Quat& q = out.rotations[static_cast<std::size_t>(f) * n + j];
      q = s.is_end_site(j) ? Quat::Identity() : (parent_change(j).conjugate() * q * change[j]).normalized();
    }
    for (std::size_t t = 0; t < clip.translated_joints.size(); ++t) {
      Vec3& v = out.translations[static_cast<std::size_t>(f) * clip.translated_joints.size() + t];
      v = parent_change(clip.translated_joints[t]).conjugate() * v;
    }
  }
  return out;
}

// The whole world turned by `world` (a Z-up rig standing along +Z at rest).
Clip turned_world(const Clip& clip, const Quat& world) {
  const Skeleton& s = *clip.skeleton;
  RawSkeleton raw;
  raw.name = s.name();
  for (int j = 0; j < s.size(); ++j) raw.add(s.joint_name(j), s.parent(j), world * s.offset_m(j), s.is_end_site(j));
  Clip out = clip;
  out.skeleton = std::make_shared<const Skeleton>(Skeleton::build(raw).value());
  for (Quat& q : out.rotations) q = (world * q * world.conjugate()).normalized();
  for (Vec3& v : out.translations) v = world * v;
  return out;
}

// Through a BVH file whose numbers are in metres times `units_per_m` / 100 centimetres
// (the writer writes centimetres): read back with the unit guessed.
Clip through_bvh_in(const Clip& clip, double units_per_m) {
  const Skeleton& s = *clip.skeleton;
  const double k = units_per_m / 100.0;
  RawSkeleton raw;
  raw.name = s.name();
  for (int j = 0; j < s.size(); ++j) raw.add(s.joint_name(j), s.parent(j), k * s.offset_m(j), s.is_end_site(j));
  Clip scaled = clip;
  scaled.skeleton = std::make_shared<const Skeleton>(Skeleton::build(raw).value());
  for (Vec3& v : scaled.translations) v *= k;
  auto read = parse_bvh(format_bvh(scaled), "rig.bvh");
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

    // A-pose: arms and forearms 45 degrees down at rest.
    std::vector<Quat> a_pose(s.size(), Quat::Identity());
    for (const auto& [joint, sign] : {std::pair{"lShldr", 1.0}, {"lForeArm", 1.0}, {"rShldr", -1.0}, {"rForeArm", -1.0}}) {
      a_pose[*s.find(joint)] = about(Vec3::UnitZ(), sign * 45.0);
    }
    // Every bone along its own local +X (a game studio's rig), each twisted about it
    // by another angle: at rest the whole skeleton lies along one line.
    std::vector<Quat> along_x(s.size(), Quat::Identity());
    for (int j = 0; j < s.size(); ++j) {
      for (int k = j + 1; k < s.size(); ++k) {
        if (s.parent(k) != j) continue;
        if (s.offset_m(k).norm() > 1e-9) {
          along_x[j] = Quat::FromTwoVectors(Vec3::UnitX(), s.offset_m(k)) * about(Vec3::UnitX(), 37.0 * j);
        }
        break;
      }
    }
    rigs_ = {
        {"A-pose", with_bone_frames(original_, a_pose)},
        {"bones along +X", with_bone_frames(original_, along_x)},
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
