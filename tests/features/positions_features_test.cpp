// Features from joint positions alone equal FeatureExtractor's for the same motion:
// staged CMU clips read through read_motion, their joints' world positions given
// in any order, at the clip's rate and resampled to the index's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <numeric>

#include "features/positions_features.hpp"
#include "features/resample.hpp"
#include "io/motion_file.hpp"
#include "skeleton/kinematics.hpp"
#include "support/cmu_clip.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

// The clip's joints as a positions rig, input joint i being skeleton joint order[i].
JointPositions positions_of(const Clip& clip, const std::vector<int>& order) {
  const Skeleton& s = *clip.skeleton;
  std::vector<int> input_of(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) input_of[static_cast<std::size_t>(order[i])] = static_cast<int>(i);
  JointPositions rig;
  rig.fps = clip.fps;
  rig.frames = clip.frames;
  rig.source = clip.source;
  for (const int j : order) {
    rig.names.push_back(s.joint_name(j));
    rig.parents.push_back(s.parent(j) < 0 ? -1 : input_of[static_cast<std::size_t>(s.parent(j))]);
    rig.end_sites.push_back(s.is_end_site(j) ? 1 : 0);
  }
  const ClipPoses poses = forward_kinematics(clip);
  for (int f = 0; f < clip.frames; ++f) {
    for (const int j : order) rig.positions_m.push_back(poses.position(f, j));
  }
  return rig;
}

std::vector<int> identity(int n) {
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  return order;
}

float largest_difference(const FeatureMatrix& a, const FeatureMatrix& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  if (a.rows() != b.rows() || a.cols() != b.cols()) return 1e9f;
  return (a - b).cwiseAbs().maxCoeff();
}

TEST(PositionsFeatures, EqualTheExtractorsOnABvhClip) {
  const Clip clip = test::load_cmu("bvh-daz/02/02_01.bvh");
  ASSERT_GT(clip.frames, 100);
  auto extractor = FeatureExtractor::create(clip.skeleton);
  ASSERT_TRUE(extractor) << extractor.error().describe();
  const FeatureMatrix expected = extractor->run(clip);
  auto got = positions_features(positions_of(clip, identity(clip.joint_count())), Vec3::UnitY());
  ASSERT_TRUE(got) << got.error().describe();
  EXPECT_LT(largest_difference(*got, expected), 1e-3f);
  // A walk moves: the features are not all zero (the comparison above means something).
  EXPECT_GT(expected.cwiseAbs().maxCoeff(), 0.3f);
}

TEST(PositionsFeatures, EqualTheExtractorsAtTheIndexRateInAnyJointOrder) {
  const Clip clip = test::load_cmu("asf-amc/14/14_06.amc");
  ASSERT_GT(clip.frames, 100);
  auto resampled = resample(clip, 30.0);
  ASSERT_TRUE(resampled) << resampled.error().describe();
  auto extractor = FeatureExtractor::create(resampled->skeleton);
  ASSERT_TRUE(extractor) << extractor.error().describe();
  const FeatureMatrix expected = extractor->run(*resampled);
  std::vector<int> order = identity(clip.joint_count());
  std::reverse(order.begin(), order.end());  // children before parents
  auto rig = resample_positions(positions_of(clip, order), 30.0);
  ASSERT_TRUE(rig) << rig.error().describe();
  EXPECT_EQ(rig->frames, resampled->frames);
  auto got = positions_features(*rig, Vec3::UnitY());
  ASSERT_TRUE(got) << got.error().describe();
  // Without a rest pose the pelvis faces its own way (its left crossed with the
  // root's height above the hips), where the extractor follows the rest pose's
  // forward; CMU's ASF pelvis leans at rest, so the heading turns while it rolls.
  ASSERT_EQ(got->rows(), expected.rows());
  const Eigen::ArrayXf frame_error = (*got - expected).cwiseAbs().rowwise().maxCoeff().array();
  std::vector<float> sorted(frame_error.data(), frame_error.data() + frame_error.size());
  std::sort(sorted.begin(), sorted.end());
  std::printf("[ positions ] 14_06 with no rest pose, per frame: median %.1f mm, 95%% %.1f mm, worst %.1f mm\n",
              1000.0 * sorted[sorted.size() / 2], 1000.0 * sorted[sorted.size() * 95 / 100],
              1000.0 * sorted.back());
  EXPECT_GT(sorted.back(), 1e-3f);  // the difference is real, and the rest pose removes it:
  JointPositions with_rest = *rig;
  const auto rest = clip.skeleton->rest_positions_m();
  for (const int j : order) with_rest.rest_m.push_back(rest[static_cast<std::size_t>(j)]);
  auto same = positions_features(with_rest, Vec3::UnitY());
  ASSERT_TRUE(same) << same.error().describe();
  EXPECT_LT(largest_difference(*same, expected), 1e-3f);
}

TEST(PositionsFeatures, ARigWithSeveralRootsGetsACommonOne) {
  Clip clip = test::load_cmu("bvh-daz/02/02_01.bvh");
  ASSERT_GT(clip.frames, 0);
  auto cut = slice(clip, 0, 40);
  ASSERT_TRUE(cut);
  JointPositions rig = positions_of(*cut, identity(cut->joint_count()));
  auto plain = positions_features(rig, Vec3::UnitY());
  ASSERT_TRUE(plain) << plain.error().describe();
  // A control bone beside the body, as Blender rigs have.
  rig.names.push_back("ik_target");
  rig.parents.push_back(-1);
  rig.end_sites.push_back(0);
  std::vector<Vec3> positions;
  const auto joints = static_cast<std::size_t>(cut->joint_count());
  for (int f = 0; f < rig.frames; ++f) {
    positions.insert(positions.end(), rig.positions_m.begin() + static_cast<std::ptrdiff_t>(f * joints),
                     rig.positions_m.begin() + static_cast<std::ptrdiff_t>((f + 1) * joints));
    positions.emplace_back(1.0, 0.0, 2.0);
  }
  rig.positions_m = positions;
  auto with_control = positions_features(rig, Vec3::UnitY());
  ASSERT_TRUE(with_control) << with_control.error().describe();
  EXPECT_LT(largest_difference(*with_control, *plain), 1e-6f);
}

TEST(PositionsFeatures, BadShapesAreUsageErrorsNamingTheProblem) {
  JointPositions rig;
  rig.source = "rig";
  rig.names = {"hips", "spine"};
  rig.parents = {-1};
  rig.frames = 1;
  rig.positions_m = {Vec3::Zero(), Vec3::UnitY()};
  auto got = positions_features(rig, Vec3::UnitY());
  ASSERT_FALSE(got);
  EXPECT_EQ(got.error().kind, ErrorKind::usage);
  EXPECT_NE(got.error().message.find("2 joint names but 1 parents"), std::string::npos) << got.error().message;
  rig.parents = {-1, 0};
  rig.positions_m[1] = Vec3(0, std::nan(""), 0);
  got = positions_features(rig, Vec3::UnitY());
  ASSERT_FALSE(got);
  EXPECT_NE(got.error().message.find("'spine' of frame 0"), std::string::npos) << got.error().message;
  // Well formed but no humanoid: the mapping's unsupported error.
  rig.positions_m[1] = Vec3::UnitY();
  got = positions_features(rig, Vec3::UnitY());
  ASSERT_FALSE(got);
  EXPECT_EQ(got.error().kind, ErrorKind::unsupported);
}

}  // namespace
}  // namespace ps
