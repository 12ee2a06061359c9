// Reading a rig's joint names: what body part and side a name such as
// "mixamorig:LeftForeArm", "Bip01 L Calf", "DEF-upper_arm.L", "CC_Base_R_Thigh",
// "L_Wrist" or CMU's "lhumerus" stands for.
//
// A name is cut at any "namespace:" or "path|" prefix, split into words (at
// punctuation, spaces, camelCase and digits), lower-cased; leading rig prefixes
// (mixamorig, bip01, cc_base, def, org, ...) and numbers are dropped; "l", "left",
// "r", "right" (also glued on, as in CMU's "lfemur" or "leftarm") give the side;
// words such as twist, roll, end, nub, ik mark a helper bone; what remains, joined,
// is looked up among each body part's synonyms.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace ps {

enum class BodyPart {
  none, root, spine, neck, head, clavicle, upper_arm, forearm, hand, thigh, shin, foot, toe,
};
enum class NameSide { none, left, right };

struct JointName {
  std::vector<std::string> words;  // after prefixes and numbers are dropped
  std::string part_word;           // the words naming the part, joined ("forearm")
  BodyPart part = BodyPart::none;
  NameSide side = NameSide::none;
  bool helper = false;             // a twist, roll, end, IK or control bone
};

JointName parse_joint_name(std::string_view name);

// The length of the prefix every name shares up to and including its last separator
// (_ : | . - or space), such as the armature name Blender's Collada export puts before
// each bone ("Hero_LeftArm"): 0 when the names share none, or are fewer than three.
// Names in angle brackets (a root made up for the rig, "<origin>") are left out.
std::size_t shared_name_prefix(const std::vector<std::string_view>& names);

// Words split as above, before anything is dropped ("LeftUpLeg" -> left, up, leg).
std::vector<std::string> split_joint_name(std::string_view name);

std::string_view body_part_name(BodyPart part);
// The synonyms of a part, first the most specific.
const std::vector<std::string_view>& body_part_synonyms(BodyPart part);

// Edit distance between two strings (for suggesting the nearest joint names).
int edit_distance(std::string_view a, std::string_view b);

}  // namespace ps
