// The automatic joint mapping over the naming conventions of the usual rigs: the staged
// CMU BVH's joints renamed as each rig names them, mapped with no file, give exactly the
// original's features.
#include <gtest/gtest.h>

#include <map>

#include "features/body_features.hpp"
#include "features/joint_names.hpp"
#include "features/rig_expression.hpp"
#include "io/motion_file.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

// The clip on a copy of its skeleton with every joint renamed by `rename` (joints
// the table does not name keep their names, with `others` in front).
Clip renamed(const Clip& clip, const std::map<std::string, std::string>& rename,
             const std::string& others) {
  const Skeleton& s = *clip.skeleton;
  RawSkeleton raw;
  raw.name = s.name() + " renamed";
  for (int j = 0; j < s.size(); ++j) {
    const auto it = rename.find(s.joint_name(j));
    raw.add(it != rename.end() ? it->second : others + s.joint_name(j), s.parent(j), s.offset_m(j),
            s.is_end_site(j));
  }
  auto built = Skeleton::build(raw);
  EXPECT_TRUE(built) << built.error().message;
  Clip out = clip;
  out.skeleton = std::make_shared<const Skeleton>(std::move(*built));
  return out;
}

// CMU's BVH names (cgspeed's Daz-friendly conversion) -> a rig's, left side; the right
// side follows by swapping the side markers in `left_to_right`.
struct Convention {
  std::string name;
  std::string others;  // prefix for the joints not named below
  std::map<std::string, std::string> centre, left;
  std::pair<std::string, std::string> left_to_right;
};

std::map<std::string, std::string> full_table(const Convention& c) {
  auto table = c.centre;
  for (const auto& [cmu, name] : c.left) {
    table[cmu] = name;
    std::string right = name;
    const auto& [l, r] = c.left_to_right;
    const auto at = right.rfind(l);
    EXPECT_NE(at, std::string::npos) << c.name << ": " << name;
    right.replace(at, l.size(), r);
    table["r" + cmu.substr(1)] = right;
  }
  return table;
}

const std::vector<Convention>& conventions() {
  static const std::vector<Convention> all = {
      {"Mixamo", "mixamorig:",
       {{"hip", "mixamorig:Hips"}, {"abdomen", "mixamorig:Spine"}, {"chest", "mixamorig:Spine2"},
        {"neck", "mixamorig:Neck"}, {"head", "mixamorig:Head"}},
       {{"lCollar", "mixamorig:LeftShoulder"}, {"lShldr", "mixamorig:LeftArm"},
        {"lForeArm", "mixamorig:LeftForeArm"}, {"lHand", "mixamorig:LeftHand"},
        {"lThumb1", "mixamorig:LeftHandThumb1"}, {"lButtock", "mixamorig:LeftHipHelper"},
        {"lThigh", "mixamorig:LeftUpLeg"}, {"lShin", "mixamorig:LeftLeg"},
        {"lFoot", "mixamorig:LeftFoot"}},
       {"Left", "Right"}},
      {"Unreal mannequin", "",
       {{"hip", "pelvis"}, {"abdomen", "spine_01"}, {"chest", "spine_03"}, {"neck", "neck_01"},
        {"head", "head"}},
       {{"lCollar", "clavicle_l"}, {"lShldr", "upperarm_l"}, {"lForeArm", "lowerarm_l"},
        {"lHand", "hand_l"}, {"lThumb1", "thumb_01_l"}, {"lButtock", "buttock_l"},
        {"lThigh", "thigh_l"}, {"lShin", "calf_l"}, {"lFoot", "foot_l"}},
       {"_l", "_r"}},
      {"Unity humanoid", "",
       {{"hip", "Hips"}, {"abdomen", "Spine"}, {"chest", "Chest"}, {"neck", "Neck"}, {"head", "Head"}},
       {{"lCollar", "LeftShoulder"}, {"lShldr", "LeftUpperArm"}, {"lForeArm", "LeftLowerArm"},
        {"lHand", "LeftHand"}, {"lThumb1", "LeftThumbProximal"}, {"lButtock", "LeftButtock"},
        {"lThigh", "LeftUpperLeg"}, {"lShin", "LeftLowerLeg"}, {"lFoot", "LeftFoot"}},
       {"Left", "Right"}},
      {"3ds Max Biped", "Bip01 ",
       {{"hip", "Bip01 Pelvis"}, {"abdomen", "Bip01 Spine"}, {"chest", "Bip01 Spine2"},
        {"neck", "Bip01 Neck"}, {"head", "Bip01 Head"}},
       {{"lCollar", "Bip01 L Clavicle"}, {"lShldr", "Bip01 L UpperArm"},
        {"lForeArm", "Bip01 L Forearm"}, {"lHand", "Bip01 L Hand"}, {"lThumb1", "Bip01 L Finger0"},
        {"lButtock", "Bip01 L Buttock"}, {"lThigh", "Bip01 L Thigh"}, {"lShin", "Bip01 L Calf"},
        {"lFoot", "Bip01 L Foot"}},
       {" L ", " R "}},
      // Rigify names the torso, neck and head all "spine": those come from the topology.
      {"Blender Rigify", "DEF-",
       {{"hip", "DEF-spine"}, {"abdomen", "DEF-spine.001"}, {"chest", "DEF-spine.003"},
        {"neck", "DEF-spine.004"}, {"head", "DEF-spine.006"}},
       {{"lCollar", "DEF-shoulder.L"}, {"lShldr", "DEF-upper_arm.L"}, {"lForeArm", "DEF-forearm.L"},
        {"lHand", "DEF-hand.L"}, {"lThumb1", "DEF-thumb.01.L"}, {"lButtock", "DEF-pelvis.L"},
        {"lThigh", "DEF-thigh.L"}, {"lShin", "DEF-shin.L"}, {"lFoot", "DEF-foot.L"}},
       {".L", ".R"}},
      {"Character Creator", "CC_Base_",
       {{"hip", "CC_Base_Hip"}, {"abdomen", "CC_Base_Waist"}, {"chest", "CC_Base_Spine02"},
        {"neck", "CC_Base_NeckTwist01"}, {"head", "CC_Base_Head"}},
       {{"lCollar", "CC_Base_L_Clavicle"}, {"lShldr", "CC_Base_L_Upperarm"},
        {"lForeArm", "CC_Base_L_Forearm"}, {"lHand", "CC_Base_L_Hand"},
        {"lThumb1", "CC_Base_L_Thumb1"}, {"lButtock", "CC_Base_L_Buttock"},
        {"lThigh", "CC_Base_L_Thigh"}, {"lShin", "CC_Base_L_Calf"}, {"lFoot", "CC_Base_L_Foot"}},
       {"_L_", "_R_"}},
      {"SMPL", "",
       {{"hip", "Pelvis"}, {"abdomen", "Spine1"}, {"chest", "Spine3"}, {"neck", "Neck"}, {"head", "Head"}},
       {{"lCollar", "L_Collar"}, {"lShldr", "L_Shoulder"}, {"lForeArm", "L_Elbow"},
        {"lHand", "L_Wrist"}, {"lThumb1", "L_Hand"}, {"lButtock", "L_Buttock"},
        {"lThigh", "L_Hip"}, {"lShin", "L_Knee"}, {"lFoot", "L_Ankle"}},
       {"L_", "R_"}},
      {"UpperLeg_L style", "",
       {{"hip", "Hips"}, {"abdomen", "Spine"}, {"chest", "Chest"}, {"neck", "Neck"}, {"head", "Head"}},
       {{"lCollar", "Shoulder_L"}, {"lShldr", "UpperArm_L"}, {"lForeArm", "LowerArm_L"},
        {"lHand", "Hand_L"}, {"lThumb1", "Thumb1_L"}, {"lButtock", "Buttock_L"},
        {"lThigh", "UpperLeg_L"}, {"lShin", "LowerLeg_L"}, {"lFoot", "Foot_L"}},
       {"_L", "_R"}},
  };
  return all;
}

class RigConventions : public ::testing::Test {
 protected:
  void SetUp() override {
    auto clip = read_motion(test::cmu("bvh-daz/02/02_01.bvh"));
    ASSERT_TRUE(clip) << clip.error().describe();
    original_ = slice(*clip, 0, std::min(clip->frames, 400)).value();
    auto extractor = FeatureExtractor::create(original_.skeleton);
    ASSERT_TRUE(extractor) << extractor.error().message;
    features_ = extractor->run(original_);
    map_ = extractor->joint_map();
  }
  Clip original_;
  FeatureMatrix features_;
  FeatureJointMap map_;
};

TEST_F(RigConventions, CmuAsfAndBvhMapAsBefore) {
  const Skeleton& bvh = *original_.skeleton;
  EXPECT_EQ(bvh.joint_name(map_.root), "hip");
  const char* expected[] = {"neck", "lShldr", "rShldr", "lForeArm", "rForeArm", "lHand", "rHand",
                            "lThigh", "rThigh", "lShin", "rShin", "lFoot", "rFoot", "head"};
  for (int k = 0; k < kFeatureJointCount; ++k) EXPECT_EQ(bvh.joint_name(map_.joints[k]), expected[k]);

  const auto amc = read_motion(test::cmu("asf-amc/02/02_01.amc"));
  ASSERT_TRUE(amc) << amc.error().describe();
  const auto map = map_feature_joints(*amc->skeleton);
  ASSERT_TRUE(map) << map.error().message;
  const char* asf[] = {"lowerneck", "lhumerus", "rhumerus", "lradius", "rradius", "lwrist", "rwrist",
                       "lfemur", "rfemur", "ltibia", "rtibia", "lfoot", "rfoot", "head"};
  EXPECT_EQ(amc->skeleton->joint_name(map->root), "root");
  for (int k = 0; k < kFeatureJointCount; ++k) {
    EXPECT_EQ(amc->skeleton->joint_name(map->joints[k]), asf[k]) << feature_joint_name(k);
  }
  EXPECT_NE(map->found_by[static_cast<int>(FeatureJoint::left_elbow)].find("lradius"), std::string::npos);
}

TEST_F(RigConventions, EveryConventionMapsWithNoFileAndGivesTheOriginalsFeatures) {
  for (const auto& convention : conventions()) {
    SCOPED_TRACE(convention.name);
    const auto table = full_table(convention);
    const Clip clip = renamed(original_, table, convention.others);
    auto extractor = FeatureExtractor::create(clip.skeleton);
    ASSERT_TRUE(extractor) << extractor.error().message;
    const auto& map = extractor->joint_map();
    EXPECT_EQ(map.root, map_.root) << clip.skeleton->joint_name(map.root) << " by " << map.root_found_by;
    for (int k = 0; k < kFeatureJointCount; ++k) {
      EXPECT_EQ(map.joints[k], map_.joints[k])
          << feature_joint_name(k) << ": " << clip.skeleton->joint_name(map.joints[k]) << " by "
          << map.found_by[k];
      EXPECT_FALSE(map.found_by[k].empty());
    }
    const FeatureMatrix features = extractor->run(clip);
    EXPECT_LT((features - features_).cwiseAbs().maxCoeff(), 1e-6f);
  }
}

// An exporter's armature name before every joint (Blender's Collada writes
// "<armature>_<bone>"), over CMU's names and over Mixamo's: the same joints.
TEST_F(RigConventions, APrefixEveryJointSharesIsNotReadAsPartOfTheName) {
  for (const std::string prefix : {"Hero_", "Armature_mixamorig:", "Knight.", "MyRig-"}) {
    SCOPED_TRACE(prefix);
    const Clip clip = renamed(original_, {}, prefix);
    const auto map = map_feature_joints(*clip.skeleton);
    ASSERT_TRUE(map) << map.error().message;
    EXPECT_EQ(map->root, map_.root);
    for (int k = 0; k < kFeatureJointCount; ++k) EXPECT_EQ(map->joints[k], map_.joints[k]) << feature_joint_name(k);
  }
  const auto mixamo = full_table(conventions().front());
  std::map<std::string, std::string> prefixed;
  for (const auto& [cmu, name] : mixamo) prefixed[cmu] = "Hero_" + name;
  const Clip clip = renamed(original_, prefixed, "Hero_mixamorig:");
  const auto map = map_feature_joints(*clip.skeleton);
  ASSERT_TRUE(map) << map.error().message;
  for (int k = 0; k < kFeatureJointCount; ++k) EXPECT_EQ(map->joints[k], map_.joints[k]) << feature_joint_name(k);
}

TEST(JointNames, SharedPrefixStopsAtASeparatorAndNeedsThreeNames) {
  EXPECT_EQ(shared_name_prefix({"Hero_Hips", "Hero_Spine", "Hero_Head"}), 5u);
  EXPECT_EQ(shared_name_prefix({"Hero_Hips", "Hero_Spine", "<origin>", "Hero_Head"}), 5u);
  EXPECT_EQ(shared_name_prefix({"lShldr", "lShin", "lFoot"}), 0u);   // no separator: a side, not a prefix
  EXPECT_EQ(shared_name_prefix({"left_arm", "left_leg", "head"}), 0u);
  EXPECT_EQ(shared_name_prefix({"a_b", "a_c"}), 0u);                  // too few to tell
  EXPECT_EQ(shared_name_prefix({"Bip01 L Calf", "Bip01 Spine", "Bip01 Head"}), 6u);
}

TEST_F(RigConventions, TopologyFillsWhatNamesDoNotGive) {
  // Rigify: no joint is named neck or head, nor hips.
  const Clip rigify = renamed(original_, full_table(conventions()[4]), "DEF-");
  const auto map = map_feature_joints(*rigify.skeleton);
  ASSERT_TRUE(map) << map.error().message;
  EXPECT_NE(map->found_by[static_cast<int>(FeatureJoint::neck)].find("topology"), std::string::npos);
  EXPECT_NE(map->found_by[static_cast<int>(FeatureJoint::head)].find("topology"), std::string::npos);
  EXPECT_NE(map->root_found_by.find("legs meet"), std::string::npos);
  // A forearm whose name says nothing: found between the upper arm and the hand.
  const Clip odd = renamed(original_, {{"lForeArm", "Segment07"}}, "");
  const auto odd_map = map_feature_joints(*odd.skeleton);
  ASSERT_TRUE(odd_map) << odd_map.error().message;
  EXPECT_EQ(odd.skeleton->joint_name(odd_map->joints[static_cast<int>(FeatureJoint::left_elbow)]),
            "Segment07");
  EXPECT_NE(odd_map->found_by[static_cast<int>(FeatureJoint::left_elbow)].find("between"),
            std::string::npos);
}

// Limbs whose names carry no side ("Thigh1", "Thigh2", numbered either way round) are
// told apart by where they are at rest: against limbs named left and right, else by the
// toes, which point forward; the features are the original's.
TEST_F(RigConventions, LimbsWhoseNamesGiveNoSideAreToldApartByGeometry) {
  auto numbered = [](bool legs, bool arms, bool left_first) {
    std::map<std::string, std::string> table;
    const char* first = left_first ? "1" : "2";
    const char* second = left_first ? "2" : "1";
    auto both = [&](const char* cmu, const char* part) {
      table[std::string("l") + cmu] = std::string(part) + first;
      table[std::string("r") + cmu] = std::string(part) + second;
    };
    if (legs) both("Thigh", "Thigh"), both("Shin", "Shin"), both("Foot", "Foot");
    if (arms) both("Shldr", "UpperArm"), both("ForeArm", "ForeArm"), both("Hand", "Hand");
    return table;
  };
  struct Case {
    const char* name;
    bool legs, arms;
    const char* cue;
  };
  for (const Case& c : {Case{"legs", true, false, "arms named left"}, Case{"arms", false, true, "legs named left"},
                        Case{"legs and arms", true, true, "toes point forward"}}) {
    for (const bool left_first : {true, false}) {
      SCOPED_TRACE(std::string(c.name) + (left_first ? ", 1 on the left" : ", 1 on the right"));
      const Clip clip = renamed(original_, numbered(c.legs, c.arms, left_first), "");
      auto extractor = FeatureExtractor::create(clip.skeleton);
      ASSERT_TRUE(extractor) << extractor.error().message;
      const auto& map = extractor->joint_map();
      for (int k = 0; k < kFeatureJointCount; ++k) {
        EXPECT_EQ(map.joints[k], map_.joints[k]) << feature_joint_name(k) << " by " << map.found_by[k];
      }
      const auto& how = map.found_by[static_cast<int>(c.legs ? FeatureJoint::right_knee : FeatureJoint::right_elbow)];
      EXPECT_NE(how.find("right by geometry"), std::string::npos) << how;
      EXPECT_NE(how.find(c.cue), std::string::npos) << how;
      if (c.legs && c.arms) {  // the arms then follow the legs found by geometry
        const auto& arm = map.found_by[static_cast<int>(FeatureJoint::left_hand)];
        EXPECT_NE(arm.find("left by geometry (the side of the legs found left)"), std::string::npos) << arm;
      }
      EXPECT_LT((extractor->run(clip) - features_).cwiseAbs().maxCoeff(), 1e-6f);
    }
  }
  // A rest pose along one line (every bone along +X) says nothing of sides: not found.
  const Clip line = renamed(with_joint_frames(original_, along_x_frames(*original_.skeleton)),
                            numbered(true, true, true), "");
  const auto map = map_feature_joints(*line.skeleton);
  ASSERT_FALSE(map);
  EXPECT_NE(map.error().message.find("left_hip"), std::string::npos) << map.error().message;
}

TEST_F(RigConventions, ANonHumanoidNamesWhatIsMissingAndTheNearestCandidates) {
  std::map<std::string, std::string> numbered;
  for (int j = 0; j < original_.skeleton->size(); ++j) {
    numbered[original_.skeleton->joint_name(j)] = "J" + std::to_string(j);
  }
  numbered["lHand"] = "Wrst_Lf";  // a near miss
  const Clip clip = renamed(original_, numbered, "");
  const auto map = map_feature_joints(*clip.skeleton);
  ASSERT_FALSE(map);
  EXPECT_EQ(map.error().kind, ErrorKind::unsupported);
  EXPECT_EQ(exit_code(map.error().kind), 5);
  const auto& message = map.error().message;
  EXPECT_NE(message.find("not a humanoid"), std::string::npos) << message;
  EXPECT_NE(message.find("left_hand (nearest: 'Wrst_Lf'"), std::string::npos) << message;
  EXPECT_NE(message.find("right_foot"), std::string::npos) << message;
  EXPECT_NE(message.find("--map"), std::string::npos) << message;
  // A mapping file still overrides, joint by joint.
  JointMapping mapping = {{"root", "J0"}};
  const char* cmu[] = {"neck", "lShldr", "rShldr", "lForeArm", "rForeArm", "lHand", "rHand",
                       "lThigh", "rThigh", "lShin", "rShin", "lFoot", "rFoot", "head"};
  for (int k = 0; k < kFeatureJointCount; ++k) mapping[std::string(feature_joint_name(k))] = numbered[cmu[k]];
  const auto mapped = map_feature_joints(*clip.skeleton, &mapping);
  ASSERT_TRUE(mapped) << mapped.error().message;
  for (int k = 0; k < kFeatureJointCount; ++k) EXPECT_EQ(mapped->joints[k], map_.joints[k]);
  EXPECT_NE(mapped->found_by[0].find("mapping file"), std::string::npos);
}

TEST(JointNames, WordsSidesAndParts) {
  struct Case {
    const char* name;
    BodyPart part;
    NameSide side;
    bool helper;
  };
  const Case cases[] = {
      {"mixamorig:LeftForeArm", BodyPart::forearm, NameSide::left, false},
      {"Bip01 R Calf", BodyPart::shin, NameSide::right, false},
      {"DEF-upper_arm.L", BodyPart::upper_arm, NameSide::left, false},
      {"DEF-thigh.R.001", BodyPart::thigh, NameSide::right, false},
      {"CC_Base_L_UpperarmTwist01", BodyPart::upper_arm, NameSide::left, true},
      {"lhumerus", BodyPart::upper_arm, NameSide::left, false},
      {"lowerneck", BodyPart::neck, NameSide::none, false},
      {"lhipjoint", BodyPart::none, NameSide::none, false},
      {"L_Hip", BodyPart::thigh, NameSide::left, false},
      {"Hips", BodyPart::root, NameSide::none, false},
      {"HeadTop_End", BodyPart::head, NameSide::none, true},
      {"LeftToeBase", BodyPart::toe, NameSide::left, false},
      {"rButtock", BodyPart::none, NameSide::right, false},
      {"leftarm", BodyPart::upper_arm, NameSide::left, false},
      {"Arm", BodyPart::none, NameSide::none, false},
  };
  for (const auto& c : cases) {
    const JointName name = parse_joint_name(c.name);
    EXPECT_EQ(name.part, c.part) << c.name << " -> " << name.part_word;
    EXPECT_EQ(name.side, c.side) << c.name;
    EXPECT_EQ(name.helper, c.helper) << c.name;
  }
  EXPECT_EQ(split_joint_name("mixamorig:LeftUpLeg"), (std::vector<std::string>{"left", "up", "leg"}));
  EXPECT_EQ(split_joint_name("Bip01 L UpperArm"),
            (std::vector<std::string>{"bip", "01", "l", "upper", "arm"}));
  EXPECT_EQ(split_joint_name("HTMLFile"), (std::vector<std::string>{"html", "file"}));
  EXPECT_EQ(edit_distance("wrist", "wrst"), 1);
}

}  // namespace
}  // namespace ps
