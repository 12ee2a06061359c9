// The 14 joints of the paper's feature vector (section 4.1) and how a skeleton's
// joints are found for them.
//
// The paper lists neck, shoulders, elbows, hands, hips, knees and feet, "14 in total",
// which names only 13; the head is the 14th (the puppet's head is fixed to its
// torso, so it carries the torso's orientation). A skeleton without a head joint uses
// its neck position for the head.
//
// Joints are found automatically (see find_feature_joints.cpp): names read by
// parse_joint_name (any of the usual rigs' conventions: CMU ASF and BVH, Mixamo,
// Unreal, Unity, 3ds Max Biped, Blender Rigify, Character Creator, SMPL, ...), then
// chosen along the limb chains (the upper arm is the upper-arm-named joint nearest
// above the forearm, the hand the nearest below), and what names do not give is taken
// from the topology (the neck is the chest's child that leads to neither arm). A user
// mapping (JSON object, feature joint name -> skeleton joint name) takes precedence.
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "skeleton/skeleton.hpp"

namespace ps {

constexpr int kFeatureJointCount = 14;
constexpr int kFeatureDims = 3 * kFeatureJointCount;  // 42 floats per frame

enum class FeatureJoint : int {
  neck = 0, left_shoulder, right_shoulder, left_elbow, right_elbow, left_hand, right_hand,
  left_hip, right_hip, left_knee, right_knee, left_foot, right_foot, head,
};

// Stable names, used in mapping files, JSON output and docs: "neck", "left_shoulder", ...
std::string_view feature_joint_name(FeatureJoint joint);
std::string_view feature_joint_name(int index);

// Feature joint name (or "root") -> skeleton joint name.
using JointMapping = std::map<std::string, std::string>;

// Reads a JSON object such as {"left_hand": "LeftWrist", "root": "Pelvis"}.
Expected<JointMapping> read_joint_mapping(const std::filesystem::path& path);
// The same from text; errors name `source`.
Expected<JointMapping> parse_joint_mapping(std::string_view text, const std::string& source);
// The mapping as that JSON object (keys sorted), as the index stores it.
std::string joint_mapping_json(const JointMapping& mapping);

// Skeleton joint indices for the body frame's origin and the 14 feature joints.
struct FeatureJointMap {
  int root = 0;  // origin of the body-centred frame (the pelvis)
  std::array<int, kFeatureJointCount> joints{};
  bool head_is_neck = false;  // the skeleton has no head joint
  // How each was found, for `info`: "name 'LeftForeArm' (left forearm)", "mapping
  // file", "topology: ...".
  std::string root_found_by;
  std::array<std::string, kFeatureJointCount> found_by;
};

// Finds the joints. A skeleton that is not a humanoid is an `unsupported` error (exit
// 5) naming every feature joint not found, the nearest candidates by name, and how to
// map them. `mapping` may be null.
Expected<FeatureJointMap> map_feature_joints(const Skeleton& skeleton,
                                             const JointMapping* mapping = nullptr);

}  // namespace ps
