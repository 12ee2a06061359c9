// The index keeps a standing pose for a rig whose rest pose does not stand: clips
// whose bones all lie along their local +X are stored with the torso pose measured
// from the first of them (one skeleton row for all), and puppet takes retargeted from
// the index keep that torso, not the straight-line rest pose. Rigs that stand are
// stored as before, without one.
#include <gtest/gtest.h>

#include <filesystem>

#include "app/import.hpp"
#include "app/stored_skeleton.hpp"
#include "core/file.hpp"
#include "features/rig_expression.hpp"
#include "index/index.hpp"
#include "io/bvh.hpp"
#include "io/motion_file.hpp"
#include "puppet/standing_pose.hpp"
#include "puppet/take_file.hpp"
#include "support/data.hpp"
#include "support/scratch_dir.hpp"

namespace ps {
namespace {

class TorsoPoseIndex : public ::testing::Test {
 protected:
  void SetUp() override {
    std::filesystem::create_directories(dir_ / "clips");
  }

  std::vector<SkeletonEntry> import_folder(const std::filesystem::path& folder, const std::string& db) {
    ImportSettings settings;
    settings.inputs = {folder};
    settings.db = dir_ / db;
    settings.jobs = 1;
    auto report = run_import(settings, {});
    EXPECT_TRUE(report) << report.error().describe();
    auto index = Index::open(dir_ / db, false);
    EXPECT_TRUE(index) << index.error().describe();
    auto skeletons = index->skeletons();
    EXPECT_TRUE(skeletons) << skeletons.error().describe();
    return skeletons ? *skeletons : std::vector<SkeletonEntry>{};
  }
  test::ScratchDir scratch_{"torso_pose"};
  const std::filesystem::path dir_ = scratch_.path();
};

TEST_F(TorsoPoseIndex, AlongXClipsShareOneRowWithTheirStandingPose) {
  auto clip = read_motion(test::cmu("bvh-daz/02/02_01.bvh"));
  ASSERT_TRUE(clip) << clip.error().describe();
  const Clip along_x = with_joint_frames(*clip, along_x_frames(*clip->skeleton));
  // Two halves of the trial on the same +X rig.
  const int half = along_x.frames / 2;
  ASSERT_TRUE(write_file_atomic(dir_ / "clips/a.bvh", format_bvh(slice(along_x, 0, half).value())));
  ASSERT_TRUE(write_file_atomic(dir_ / "clips/b.bvh", format_bvh(slice(along_x, half, along_x.frames).value())));

  const auto skeletons = import_folder(dir_ / "clips", "x.db");
  ASSERT_EQ(skeletons.size(), 1u);
  auto stored = skeleton_from_json(skeletons[0].definition);
  ASSERT_TRUE(stored) << stored.error().describe();
  ASSERT_EQ(stored->torso_pose.size(), static_cast<std::size_t>(stored->skeleton->size()));
  // It is the standing pose of one of the two clips, as read back.
  bool from_a_clip = false;
  for (const char* name : {"a.bvh", "b.bvh"}) {
    auto read = read_motion(dir_ / "clips" / name);
    ASSERT_TRUE(read) << read.error().describe();
    const auto standing = torso_pose_for(*read);
    ASSERT_TRUE(standing);
    ASSERT_EQ(standing->size(), stored->torso_pose.size());
    bool same = true;
    for (std::size_t j = 0; j < standing->size(); ++j) same = same && (*standing)[j].isApprox(stored->torso_pose[j], 1e-9);
    from_a_clip = from_a_clip || same;
  }
  EXPECT_TRUE(from_a_clip);

  // A take retargeted from the index keeps that torso: its shoulders sit where the
  // standing pose puts them, not on the straight line of the rest pose.
  auto take = read_take(std::filesystem::path(PUPPETSEARCH_SOURCE_DIR) / "examples/jumping-jacks.take.csv");
  ASSERT_TRUE(take) << take.error().describe();
  auto query = QuerySkeleton::create(*stored);
  ASSERT_TRUE(query) << query.error().describe();
  auto features = (*query)->take_features(*take, 30.0, 0.0);
  ASSERT_TRUE(features) << features.error().describe();
  StoredSkeleton bare = *stored;
  bare.torso_pose.clear();
  auto straight = QuerySkeleton::create(bare);
  ASSERT_TRUE(straight) << straight.error().describe();
  const FeatureMatrix line = (*straight)->take_features(*take, 30.0, 0.0).value();
  EXPECT_GT((*features - line).cwiseAbs().maxCoeff(), 0.05f);
  // The neck stands above the root in the body frame (the straight-line rest pose
  // puts it anywhere).
  const int neck = 3 * static_cast<int>(FeatureJoint::neck);
  EXPECT_GT((*features)(0, neck + 1), 0.3f);
}

TEST_F(TorsoPoseIndex, RigsThatStandAreStoredWithoutOne) {
  std::filesystem::create_directories(dir_ / "cmu");
  std::filesystem::copy_file(test::cmu("bvh-daz/02/02_01.bvh"), dir_ / "cmu/02_01.bvh");
  const auto skeletons = import_folder(dir_ / "cmu", "cmu.db");
  ASSERT_EQ(skeletons.size(), 1u);
  EXPECT_EQ(skeletons[0].definition.find("torso_pose"), std::string::npos);
  EXPECT_TRUE(skeleton_from_json(skeletons[0].definition)->torso_pose.empty());
}

}  // namespace
}  // namespace ps
