#include "features/feature_joints.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/file.hpp"
#include "core/json_text.hpp"

namespace ps {

namespace {

constexpr std::array<std::string_view, kFeatureJointCount> kNames = {
    "neck",      "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_hand", "right_hand",    "left_hip",       "right_hip",  "left_knee",
    "right_knee", "left_foot",    "right_foot",     "head"};

// Name patterns per joint; in side patterns {s} is "l"/"r" and {side} "left"/"right".
// Order matters: the first pattern found wins (CMU ASF has both lwrist and lhand).
const std::vector<std::string_view> kRootPatterns = {
    "hips", "hip", "pelvis", "bip01 pelvis", "bip001 pelvis", "root"};
const std::vector<std::string_view> kNeckPatterns = {
    "lowerneck", "neck", "neck_01", "neck1", "bip01 neck", "bip001 neck"};
const std::vector<std::string_view> kHeadPatterns = {"head", "bip01 head", "bip001 head"};
const std::vector<std::string_view> kShoulderPatterns = {
    "{s}humerus", "{s}shldr", "{side}arm", "upperarm_{s}", "{s}_upperarm",
    "bip01 {s} upperarm", "bip001 {s} upperarm", "{s}_shoulder", "{side}upperarm",
    "{side}_upper_arm", "{side}_arm"};
const std::vector<std::string_view> kElbowPatterns = {
    "{s}radius", "{s}forearm", "{side}forearm", "lowerarm_{s}", "{s}_forearm",
    "bip01 {s} forearm", "bip001 {s} forearm", "{s}_elbow", "{side}lowerarm",
    "{side}_lower_arm", "{side}_forearm", "{side}_elbow"};
const std::vector<std::string_view> kHandPatterns = {
    "{s}wrist", "{s}hand", "{side}hand", "hand_{s}", "{s}_hand", "bip01 {s} hand",
    "bip001 {s} hand", "{s}_wrist", "{side}_hand", "{side}_wrist"};
const std::vector<std::string_view> kHipPatterns = {
    "{s}femur", "{s}thigh", "{side}upleg", "thigh_{s}", "{s}_thigh", "bip01 {s} thigh",
    "bip001 {s} thigh", "{s}_hip", "{side}upperleg", "{side}_upper_leg", "{side}_hip",
    "{side}_thigh"};
const std::vector<std::string_view> kKneePatterns = {
    "{s}tibia", "{s}shin", "{side}leg", "calf_{s}", "{s}_calf", "bip01 {s} calf",
    "bip001 {s} calf", "{s}_knee", "{side}lowerleg", "{side}_lower_leg", "{side}_knee",
    "{side}_shin"};
const std::vector<std::string_view> kFootPatterns = {
    "{s}foot", "{side}foot", "foot_{s}", "{s}_foot", "bip01 {s} foot", "bip001 {s} foot",
    "{s}_ankle", "{side}_foot", "{side}_ankle"};

std::string expand(std::string_view pattern, bool left) {
  std::string out(pattern);
  for (const auto& [key, value] : {std::pair<std::string_view, std::string_view>{
                                       "{side}", left ? "left" : "right"},
                                   {"{s}", left ? "l" : "r"}}) {
    for (std::size_t at; (at = out.find(key)) != std::string::npos;) out.replace(at, key.size(), value);
  }
  return out;
}

// Lower case, without any "namespace:" or "path|" prefix.
std::string normalise(std::string_view name) {
  const auto cut = name.find_last_of(":|");
  if (cut != std::string_view::npos) name.remove_prefix(cut + 1);
  std::string out(name);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

const std::vector<std::string_view>& patterns_for(FeatureJoint joint) {
  switch (joint) {
    case FeatureJoint::neck: return kNeckPatterns;
    case FeatureJoint::head: return kHeadPatterns;
    case FeatureJoint::left_shoulder: case FeatureJoint::right_shoulder: return kShoulderPatterns;
    case FeatureJoint::left_elbow: case FeatureJoint::right_elbow: return kElbowPatterns;
    case FeatureJoint::left_hand: case FeatureJoint::right_hand: return kHandPatterns;
    case FeatureJoint::left_hip: case FeatureJoint::right_hip: return kHipPatterns;
    case FeatureJoint::left_knee: case FeatureJoint::right_knee: return kKneePatterns;
    case FeatureJoint::left_foot: case FeatureJoint::right_foot: return kFootPatterns;
  }
  return kNeckPatterns;
}

bool is_left(FeatureJoint joint) {
  switch (joint) {
    case FeatureJoint::left_shoulder: case FeatureJoint::left_elbow:
    case FeatureJoint::left_hand: case FeatureJoint::left_hip:
    case FeatureJoint::left_knee: case FeatureJoint::left_foot: return true;
    default: return false;
  }
}

}  // namespace

std::string_view feature_joint_name(FeatureJoint joint) { return kNames[static_cast<int>(joint)]; }
std::string_view feature_joint_name(int index) { return kNames[index]; }

Expected<JointMapping> parse_joint_mapping(std::string_view text, const std::string& source) {
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return file_error(ErrorKind::bad_input, source, "not valid JSON: {}", e.what());
  }
  if (!json.is_object()) {
    return file_error(ErrorKind::bad_input, source,
                      "a joint mapping must be a JSON object such as {{\"left_hand\": \"LeftWrist\"}}");
  }
  JointMapping mapping;
  for (const auto& [key, value] : json.items()) {
    const bool known = key == "root" || std::find(kNames.begin(), kNames.end(), key) != kNames.end();
    if (!known) {
      return file_error(ErrorKind::bad_input, source, "unknown feature joint '{}' (known: root, {})",
                        key, fmt::join(kNames, ", "));
    }
    if (!value.is_string()) {
      return file_error(ErrorKind::bad_input, source,
                        "the value for '{}' must be a joint name (a string)", key);
    }
    mapping[key] = value.get<std::string>();
  }
  return mapping;
}

std::string joint_mapping_json(const JointMapping& mapping) {
  return json_text(nlohmann::json(mapping));
}

Expected<JointMapping> read_joint_mapping(const std::filesystem::path& path) {
  auto text = read_file(path, 1 << 20);
  if (!text) return text.take_error();
  return parse_joint_mapping(*text, path.string());
}

Expected<FeatureJointMap> map_feature_joints(const Skeleton& skeleton, const JointMapping* mapping) {
  std::map<std::string, int> by_normalised;
  for (int j = 0; j < skeleton.size(); ++j) {
    if (!skeleton.is_end_site(j)) by_normalised.emplace(normalise(skeleton.joint_name(j)), j);
  }
  auto lookup = [&](std::string_view key, const std::vector<std::string_view>& patterns,
                    bool left) -> Expected<int> {
    if (mapping != nullptr) {
      if (const auto it = mapping->find(std::string(key)); it != mapping->end()) {
        if (const auto found = skeleton.find(it->second)) return *found;
        return make_error(ErrorKind::unsupported,
                          "the joint mapping names '{}' for {}, but the skeleton has no such joint",
                          it->second, key);
      }
    }
    for (const auto pattern : patterns) {
      if (const auto it = by_normalised.find(expand(pattern, left)); it != by_normalised.end()) {
        return it->second;
      }
    }
    return make_error(ErrorKind::unsupported, "{}", key);
  };

  FeatureJointMap map;
  std::vector<std::string> missing;
  if (auto root = lookup("root", kRootPatterns, false)) {
    map.root = *root;
  } else if (root.error().message != "root") {
    return root.take_error();
  }  // else: fall back to the skeleton's root joint, index 0
  for (int i = 0; i < kFeatureJointCount; ++i) {
    const auto joint = static_cast<FeatureJoint>(i);
    auto found = lookup(kNames[i], patterns_for(joint), is_left(joint));
    if (found) {
      map.joints[i] = *found;
    } else if (found.error().message != kNames[i]) {
      return found.take_error();
    } else if (joint != FeatureJoint::head) {
      missing.emplace_back(kNames[i]);
    }
  }
  if (!missing.empty()) {
    return make_error(
        ErrorKind::unsupported,
        "skeleton '{}' has no joint for {} (its joints: {}). Map them in a JSON file, e.g. "
        "{{\"{}\": \"<joint name>\"}}, and pass it with --map FILE",
        skeleton.name(), fmt::join(missing, ", "),
        [&] {
          std::vector<std::string> names;
          for (int j = 0; j < skeleton.size() && names.size() < 60; ++j) {
            if (!skeleton.is_end_site(j)) names.push_back(skeleton.joint_name(j));
          }
          return fmt::format("{}", fmt::join(names, ", "));
        }(),
        missing.front());
  }
  if (!lookup("head", kHeadPatterns, false)) {
    map.joints[static_cast<int>(FeatureJoint::head)] = map.joints[static_cast<int>(FeatureJoint::neck)];
    map.head_is_neck = true;
  }
  return map;
}

}  // namespace ps
