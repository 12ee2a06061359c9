// Raw -> runtime skeleton building, and forward kinematics on a small chain.
#include <gtest/gtest.h>

#include <cmath>

#include "skeleton/kinematics.hpp"
#include "skeleton/skeleton.hpp"

namespace ps {
namespace {

TEST(Skeleton, RejectsInvalidRawSkeletons) {
  EXPECT_FALSE(Skeleton::build(RawSkeleton{}));
  RawSkeleton two_roots;
  two_roots.add("a", -1, Vec3::Zero());
  two_roots.add("b", -1, Vec3::Zero());
  EXPECT_FALSE(Skeleton::build(two_roots));
  RawSkeleton cycle;  // root plus a - b - a, unreachable from the root
  cycle.add("root", -1, Vec3::Zero());
  cycle.add("a", 2, Vec3::Zero());
  cycle.add("b", 1, Vec3::Zero());
  const auto cyclic = Skeleton::build(cycle);
  ASSERT_FALSE(cyclic);
  EXPECT_NE(cyclic.error().message.find("cycle"), std::string::npos);
  RawSkeleton duplicate;
  duplicate.add("root", -1, Vec3::Zero());
  duplicate.add("a", 0, Vec3::Zero());
  duplicate.add("a", 0, Vec3::Zero());
  EXPECT_FALSE(Skeleton::build(duplicate));
  RawSkeleton bad_offset;
  bad_offset.add("root", -1, Vec3(std::nan(""), 0, 0));
  EXPECT_FALSE(Skeleton::build(bad_offset));
}

TEST(Skeleton, DeepChainIsRejectedWithoutRecursion) {
  RawSkeleton chain;
  chain.add("j0", -1, Vec3::Zero());
  for (int i = 1; i < 100000; ++i) chain.add("j" + std::to_string(i), i - 1, Vec3::UnitY());
  const auto built = Skeleton::build(chain);
  ASSERT_FALSE(built);
  EXPECT_NE(built.error().message.find("deeper"), std::string::npos);
}

TEST(Skeleton, OrdersDepthFirstParentsFirst) {
  RawSkeleton raw;
  raw.add("hand", 2, Vec3(0.3, 0, 0));     // 0
  raw.add("root", -1, Vec3(0, 1, 0));      // 1
  raw.add("arm", 1, Vec3(0.2, 0.5, 0));    // 2
  raw.add("leg", 1, Vec3(0.1, -0.5, 0));   // 3
  std::vector<int> order;
  const auto skeleton = Skeleton::build(raw, &order);
  ASSERT_TRUE(skeleton);
  ASSERT_EQ(skeleton->size(), 4);
  for (int j = 1; j < skeleton->size(); ++j) EXPECT_LT(skeleton->parent(j), j);
  EXPECT_EQ(skeleton->joint_name(0), "root");
  EXPECT_EQ(skeleton->joint_name(1), "arm");
  EXPECT_EQ(skeleton->joint_name(2), "hand");
  EXPECT_EQ(skeleton->joint_name(3), "leg");
  EXPECT_EQ(order, (std::vector<int>{2, 0, 1, 3}));
  EXPECT_EQ(skeleton->find("leg"), 3);
  EXPECT_FALSE(skeleton->find("tail").has_value());
  const auto rest = skeleton->rest_positions_m();
  EXPECT_NEAR((rest[2] - Vec3(0.5, 1.5, 0)).norm(), 0, 1e-12);
}

TEST(Kinematics, RotatesChildrenAndTranslatesRoot) {
  RawSkeleton raw;
  raw.add("root", -1, Vec3::Zero());
  raw.add("elbow", 0, Vec3(1, 0, 0));
  raw.add("hand", 1, Vec3(1, 0, 0), true);
  Clip clip;
  clip.skeleton = std::make_shared<Skeleton>(*Skeleton::build(raw));
  clip.frames = 1;
  clip.translated_joints = {0};
  clip.translations = {Vec3(0, 2, 0)};
  // Root turns 90 degrees about +Z, elbow another 90: the hand ends up at (-1, 3, 0).
  clip.rotations = {axis_rotation(Axis::z, kPi / 2), axis_rotation(Axis::z, kPi / 2), Quat::Identity()};
  ASSERT_TRUE(clip.validate());
  const auto poses = forward_kinematics(clip);
  EXPECT_NEAR((poses.position(0, 1) - Vec3(0, 3, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((poses.position(0, 2) - Vec3(-1, 3, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(poses.rotation(0, 2).angularDistance(axis_rotation(Axis::z, kPi)), 0, 1e-12);
}

TEST(Clip, ValidateCatchesShapeMismatchAndSliceChecksRange) {
  RawSkeleton raw;
  raw.add("root", -1, Vec3::Zero());
  Clip clip;
  clip.skeleton = std::make_shared<Skeleton>(*Skeleton::build(raw));
  clip.frames = 2;
  clip.translated_joints = {0};
  clip.rotations = {Quat::Identity()};
  clip.translations = {Vec3::Zero(), Vec3::Zero()};
  EXPECT_FALSE(clip.validate());
  clip.rotations.push_back(Quat::Identity());
  EXPECT_TRUE(clip.validate());
  clip.rotations[1].x() = std::nan("");  // a rotation from an angle past a double's range
  const auto bad = clip.validate();
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("frame 1: a joint rotation is not a finite rotation"), std::string::npos)
      << bad.error().describe();
  clip.rotations[1] = Quat::Identity();
  EXPECT_FALSE(slice(clip, 1, 1));
  EXPECT_FALSE(slice(clip, 0, 3));
  const auto one = slice(clip, 1, 2);
  ASSERT_TRUE(one);
  EXPECT_EQ(one->frames, 1);
  EXPECT_TRUE(one->validate());
}

}  // namespace
}  // namespace ps
