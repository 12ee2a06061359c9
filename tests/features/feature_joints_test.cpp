// Finding the 14 feature joints in skeletons of every naming scheme.
#include <gtest/gtest.h>

#include <fstream>

#include <unistd.h>

#include "core/file.hpp"
#include "features/feature_joints.hpp"
#include "io/motion_file.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

// A humanoid skeleton with the given names for root, neck, head, and the left-side
// shoulder, elbow, hand, hip, knee, foot ({s} replaced by L/R variants by caller).
Skeleton humanoid(const std::vector<std::string>& names) {
  RawSkeleton raw;
  const int root = raw.add(names[0], -1, Vec3(0, 1, 0));
  const int neck = raw.add(names[1], root, Vec3(0, 0.5, 0));
  if (!names[2].empty()) raw.add(names[2], neck, Vec3(0, 0.1, 0));
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;
    const int base = 3 + side * 6;
    const int shoulder = raw.add(names[base], neck, Vec3(0.2 * x, 0, 0));
    const int elbow = raw.add(names[base + 1], shoulder, Vec3(0.3 * x, 0, 0));
    raw.add(names[base + 2], elbow, Vec3(0.3 * x, 0, 0));
    const int hip = raw.add(names[base + 3], root, Vec3(0.1 * x, 0, 0));
    const int knee = raw.add(names[base + 4], hip, Vec3(0, -0.45, 0));
    raw.add(names[base + 5], knee, Vec3(0, -0.45, 0));
  }
  return *Skeleton::build(raw);
}

TEST(FeatureJoints, MissingJointsAreListedWithHowToMapThem) {
  // The left arm's names say nothing; the right knee's neither, but the topology
  // finds it between the thigh and the foot.
  const Skeleton skeleton = humanoid({"Hips", "Neck", "Head", "Seg_A", "Seg_B", "Wr_Lt",
                                      "LeftUpLeg", "LeftLeg", "LeftFoot", "RightArm", "RightForeArm",
                                      "RightHand", "RightUpLeg", "Sh_R", "RightFoot"});
  const auto map = map_feature_joints(skeleton);
  ASSERT_FALSE(map);
  EXPECT_EQ(map.error().kind, ErrorKind::unsupported);
  EXPECT_NE(map.error().message.find("left_hand"), std::string::npos) << map.error().message;
  EXPECT_NE(map.error().message.find("left_elbow"), std::string::npos);
  EXPECT_EQ(map.error().message.find("right_knee"), std::string::npos);
  EXPECT_NE(map.error().message.find("--map"), std::string::npos);
  // Names the nearest candidates.
  EXPECT_NE(map.error().message.find("left_hand (nearest: 'Wr_Lt'"), std::string::npos)
      << map.error().message;

  JointMapping mapping{{"left_shoulder", "Seg_A"}, {"left_elbow", "Seg_B"}, {"left_hand", "Wr_Lt"}};
  const auto mapped = map_feature_joints(skeleton, &mapping);
  ASSERT_TRUE(mapped) << mapped.error().message;
  EXPECT_EQ(skeleton.joint_name(mapped->joints[static_cast<int>(FeatureJoint::left_hand)]),
            "Wr_Lt");
  JointMapping wrong{{"left_hand", "NoSuchJoint"}};
  const auto bad = map_feature_joints(skeleton, &wrong);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("NoSuchJoint"), std::string::npos);
}

TEST(FeatureJoints, BuiltInNamingSchemes) {
  const std::vector<std::vector<std::string>> schemes = {
      {"mixamorig:Hips", "mixamorig:Neck", "mixamorig:Head", "mixamorig:LeftArm",
       "mixamorig:LeftForeArm", "mixamorig:LeftHand", "mixamorig:LeftUpLeg", "mixamorig:LeftLeg",
       "mixamorig:LeftFoot", "mixamorig:RightArm", "mixamorig:RightForeArm", "mixamorig:RightHand",
       "mixamorig:RightUpLeg", "mixamorig:RightLeg", "mixamorig:RightFoot"},
      {"Bip01 Pelvis", "Bip01 Neck", "Bip01 Head", "Bip01 L UpperArm", "Bip01 L Forearm",
       "Bip01 L Hand", "Bip01 L Thigh", "Bip01 L Calf", "Bip01 L Foot", "Bip01 R UpperArm",
       "Bip01 R Forearm", "Bip01 R Hand", "Bip01 R Thigh", "Bip01 R Calf", "Bip01 R Foot"},
      {"pelvis", "neck_01", "head", "upperarm_l", "lowerarm_l", "hand_l", "thigh_l", "calf_l",
       "foot_l", "upperarm_r", "lowerarm_r", "hand_r", "thigh_r", "calf_r", "foot_r"},
      {"Pelvis", "Neck", "Head", "L_Shoulder", "L_Elbow", "L_Wrist", "L_Hip", "L_Knee", "L_Ankle",
       "R_Shoulder", "R_Elbow", "R_Wrist", "R_Hip", "R_Knee", "R_Ankle"},
      {"hip", "neck", "head", "lShldr", "lForeArm", "lHand", "lThigh", "lShin", "lFoot", "rShldr",
       "rForeArm", "rHand", "rThigh", "rShin", "rFoot"},
  };
  for (const auto& names : schemes) {
    const Skeleton skeleton = humanoid(names);
    const auto map = map_feature_joints(skeleton);
    ASSERT_TRUE(map) << names[0] << ": " << map.error().message;
    EXPECT_EQ(skeleton.joint_name(map->root), names[0]);
    EXPECT_EQ(skeleton.joint_name(map->joints[static_cast<int>(FeatureJoint::neck)]), names[1]);
    EXPECT_EQ(skeleton.joint_name(map->joints[static_cast<int>(FeatureJoint::head)]), names[2]);
    EXPECT_EQ(skeleton.joint_name(map->joints[static_cast<int>(FeatureJoint::left_hand)]), names[5]);
    EXPECT_EQ(skeleton.joint_name(map->joints[static_cast<int>(FeatureJoint::right_knee)]),
              names[13]);
    EXPECT_EQ(skeleton.joint_name(map->joints[static_cast<int>(FeatureJoint::right_foot)]),
              names[14]);
    EXPECT_FALSE(map->head_is_neck);
  }
}

TEST(FeatureJoints, HeadFallsBackToNeck) {
  const Skeleton skeleton = humanoid({"Hips", "Neck", "", "LeftArm", "LeftForeArm", "LeftHand",
                                      "LeftUpLeg", "LeftLeg", "LeftFoot", "RightArm", "RightForeArm",
                                      "RightHand", "RightUpLeg", "RightLeg", "RightFoot"});
  const auto map = map_feature_joints(skeleton);
  ASSERT_TRUE(map);
  EXPECT_TRUE(map->head_is_neck);
  EXPECT_EQ(map->joints[static_cast<int>(FeatureJoint::head)],
            map->joints[static_cast<int>(FeatureJoint::neck)]);
}

TEST(FeatureJoints, MappingFileErrors) {
  const auto dir = std::filesystem::temp_directory_path() / ("ps_map_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(write_file_atomic(dir / "ok.json", R"({"left_hand": "Wrist_Left", "root": "Pelvis"})"));
  ASSERT_TRUE(write_file_atomic(dir / "bad.json", R"({"left_hnd": "x"})"));
  ASSERT_TRUE(write_file_atomic(dir / "broken.json", R"({"left_hand": )"));
  ASSERT_TRUE(write_file_atomic(dir / "array.json", R"(["left_hand"])"));
  const auto good = read_joint_mapping(dir / "ok.json");
  ASSERT_TRUE(good);
  EXPECT_EQ(good->at("left_hand"), "Wrist_Left");
  const auto unknown = read_joint_mapping(dir / "bad.json");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("left_hnd"), std::string::npos);
  EXPECT_FALSE(read_joint_mapping(dir / "broken.json"));
  EXPECT_FALSE(read_joint_mapping(dir / "array.json"));
  // Broken JSON is located: a bare word on line 2, column 3.
  const auto located = parse_joint_mapping("{\"left_hand\":\n  LeftWrist}\n", "bones.json");
  ASSERT_FALSE(located);
  EXPECT_EQ(located.error().describe().rfind("bones.json:2:3: not valid JSON: ", 0), 0u) << located.error().describe();
  EXPECT_EQ(located.error().describe().find("json.exception"), std::string::npos) << located.error().describe();
  EXPECT_EQ(read_joint_mapping(dir / "none.json").error().kind, ErrorKind::io);
  std::filesystem::remove_all(dir);
}

TEST(FeatureJoints, RealCmuSkeletonsMap) {
  const auto amc = read_motion(test::cmu("asf-amc/14/14_06.amc"));
  ASSERT_TRUE(amc) << amc.error().describe();
  const auto map = map_feature_joints(*amc->skeleton);
  ASSERT_TRUE(map) << map.error().message;
  const Skeleton& s = *amc->skeleton;
  EXPECT_EQ(s.joint_name(map->root), "root");
  EXPECT_EQ(s.joint_name(map->joints[static_cast<int>(FeatureJoint::neck)]), "lowerneck");
  EXPECT_EQ(s.joint_name(map->joints[static_cast<int>(FeatureJoint::left_hand)]), "lwrist");
  EXPECT_EQ(s.joint_name(map->joints[static_cast<int>(FeatureJoint::right_knee)]), "rtibia");

  const auto bvh = read_motion(test::cmu("bvh-daz/13/13_11.bvh"));
  ASSERT_TRUE(bvh) << bvh.error().describe();
  const auto bvh_map = map_feature_joints(*bvh->skeleton);
  ASSERT_TRUE(bvh_map) << bvh_map.error().message;
  EXPECT_EQ(bvh->skeleton->joint_name(bvh_map->root), "hip");
  EXPECT_EQ(bvh->skeleton->joint_name(bvh_map->joints[static_cast<int>(FeatureJoint::left_elbow)]),
            "lForeArm");
}

}  // namespace
}  // namespace ps
