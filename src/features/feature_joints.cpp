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
    // Where it went wrong as file:line:column, and nlohmann's reason without its
    // "[json.exception.parse_error.101] parse error at line 2, column 3: " prefix.
    const std::size_t at = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    const std::string_view before = text.substr(0, at);
    const int line = 1 + static_cast<int>(std::count(before.begin(), before.end(), '\n'));
    const std::size_t line_start = before.rfind('\n');
    const int column = 1 + static_cast<int>(line_start == std::string_view::npos ? at : at - line_start - 1);
    std::string reason = e.what();
    if (const auto colon = reason.find(": "); colon != std::string::npos) reason.erase(0, colon + 2);
    return located_error(ErrorKind::bad_input, source, line, column, "not valid JSON: {}", reason);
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
