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

}  // namespace ps
