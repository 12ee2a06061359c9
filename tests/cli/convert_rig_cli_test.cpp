// `convert --rest --up --unit`: a clip written on another rig (rest pose, up axis, BVH
// unit) keeps its joints' world positions, and bad combinations are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "cli/run_cli.hpp"
#include "io/motion_file.hpp"
#include "skeleton/kinematics.hpp"
#include "support/data.hpp"
#include "support/scratch_dir.hpp"

namespace ps {
namespace {

class ConvertRig : public ::testing::Test {
 protected:
  void SetUp() override {
    auto clip = read_motion(test::cmu("asf-amc/02/02_01.amc"));
    ASSERT_TRUE(clip) << clip.error().describe();
    original_ = slice(*clip, 0, 240).value();
  }

  // The converted clip read back (its unit guessed), after a successful convert.
  Clip convert(const std::string& name, const std::string& options) {
    const auto out = dir_ / name;
    const CliRun run_ = run("convert " + test::cmu("asf-amc/02/02_01.amc").string() + " " + out.string() +
                            " --range 0:240 " + options);
    EXPECT_EQ(run_.status, 0) << run_.err;
    auto clip = read_motion(out);
    EXPECT_TRUE(clip) << clip.error().describe();
    return clip ? *clip : Clip{};
  }
  // The largest distance between the original's joints (turned by `world`) and the clip's.
  double worst_distance(const Clip& clip, const Quat& world) const {
    const ClipPoses a = forward_kinematics(original_), b = forward_kinematics(clip);
    EXPECT_EQ(a.positions_m.size(), b.positions_m.size());
    double worst = 0;
    for (std::size_t i = 0; i < std::min(a.positions_m.size(), b.positions_m.size()); ++i) {
      worst = std::max(worst, (world * a.positions_m[i] - b.positions_m[i]).norm());
    }
    return worst;
  }
  test::ScratchDir scratch_{"convert_rig"};
  const std::filesystem::path dir_ = scratch_.path();
  Clip original_;
};

TEST_F(ConvertRig, AlongXZUpInchesKeepsTheMotion) {
  const Clip clip = convert("x.bvh", "--rest along-x --up z --unit inch");
  ASSERT_GT(clip.frames, 0);
  // Every bone lies along its joint's local +X at rest.
  const Skeleton& s = *clip.skeleton;
  int bones = 0;
  for (int j = 1; j < s.size(); ++j) {
    const Vec3& offset = s.offset_m(j);
    if (offset.norm() < 1e-3) continue;
    EXPECT_LT(offset.tail<2>().norm(), 1e-4) << s.joint_name(j);
    ++bones;
  }
  EXPECT_GT(bones, 20);
  // The joints stand along +Z where they stood along +Y, in metres (the inch unit was
  // guessed back), to the writer's precision.
  const Quat z_up(Eigen::AngleAxisd(std::acos(-1.0) / 2, Vec3::UnitX()));
  EXPECT_LT(worst_distance(clip, z_up), 1e-3);
  // The file's numbers are inches: read as inches, the same.
  ReadOptions inches;
  inches.bvh_unit_m = 0.0254;
  auto read = read_motion(dir_ / "x.bvh", inches);
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_LT(worst_distance(*read, z_up), 1e-3);
}

TEST_F(ConvertRig, APoseInMetresKeepsTheMotion) {
  const Clip clip = convert("a.bvh", "--rest a-pose --unit m");
  ASSERT_GT(clip.frames, 0);
  EXPECT_LT(worst_distance(clip, Quat::Identity()), 1e-3);
  // At rest the left forearm points 45 degrees below the horizontal.
  const auto rest = clip.skeleton->rest_positions_m();
  const Vec3 forearm = rest[*clip.skeleton->find("lwrist")] - rest[*clip.skeleton->find("lradius")];
  EXPECT_NEAR(std::asin(-forearm.normalized().y()) * 180.0 / std::acos(-1.0), 45.0, 5.0);
}

TEST_F(ConvertRig, RefusesWhatItCannotWrite) {
  const auto glb = dir_ / "x.glb";
  const CliRun unit = run("convert " + test::cmu("asf-amc/02/02_01.amc").string() + " " + glb.string() + " --unit m");
  EXPECT_EQ(unit.status, 2);
  EXPECT_NE(unit.err.find("--unit"), std::string::npos) << unit.err;
  EXPECT_FALSE(std::filesystem::exists(glb));
  EXPECT_EQ(run("convert " + test::cmu("asf-amc/02/02_01.amc").string() + " " + (dir_ / "y.bvh").string() +
                " --rest t-pose")
                .status,
            2);
  // An A-pose needs a rest pose that stands: not one lying along +X.
  convert("x.bvh", "--rest along-x");
  const CliRun a_pose = run("convert " + (dir_ / "x.bvh").string() + " " + (dir_ / "a.bvh").string() + " --rest a-pose");
  EXPECT_NE(a_pose.status, 0);
  EXPECT_NE(a_pose.err.find("does not stand"), std::string::npos) << a_pose.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "a.bvh"));
}

}  // namespace
}  // namespace ps
