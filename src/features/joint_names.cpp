#include "features/joint_names.hpp"

#include <optional>

#include <algorithm>
#include <array>
#include <cctype>
#include <utility>

namespace ps {

namespace {

struct PartWords {
  BodyPart part;
  std::vector<std::string_view> words;
};

// "hip", "shoulder", "leg" and "arm" mean a limb joint only with a side ("L_Hip",
// "LeftArm"); an unsided "hip" is the pelvis. Mixamo's and Unity's "LeftShoulder" is
// the clavicle and SMPL's "L_Shoulder" the upper arm: both are upper-arm candidates,
// and the mapper takes the one nearest the elbow.
const std::vector<PartWords>& part_table() {
  static const std::vector<PartWords> table = {
      {BodyPart::root, {"hips", "hip", "pelvis", "root"}},
      {BodyPart::spine, {"spine", "abdomen", "chest", "upperchest", "torso", "waist", "lowerback",
                         "upperback", "back", "thorax", "belly", "ribcage"}},
      {BodyPart::neck, {"lowerneck", "neck", "upperneck", "cervical"}},
      {BodyPart::head, {"head", "skull"}},
      {BodyPart::clavicle, {"clavicle", "collar", "clav", "collarbone", "scapula"}},
      {BodyPart::upper_arm, {"upperarm", "uparm", "humerus", "shldr", "arm", "shoulder"}},
      {BodyPart::forearm, {"forearm", "lowerarm", "loarm", "radius", "ulna", "elbow"}},
      {BodyPart::hand, {"wrist", "hand"}},
      {BodyPart::thigh, {"thigh", "upleg", "upperleg", "femur", "hip"}},
      {BodyPart::shin, {"shin", "calf", "lowerleg", "loleg", "tibia", "knee", "leg", "crus"}},
      {BodyPart::foot, {"foot", "ankle"}},
      {BodyPart::toe, {"toe", "toes", "toebase", "ball", "toetip"}},
  };
  return table;
}

bool is_sided_only(std::string_view word) {
  return word == "shoulder" || word == "arm" || word == "leg";
}

// Rig prefixes dropped from the front of a name.
bool is_prefix_word(std::string_view word) {
  static const std::array<std::string_view, 14> words = {
      "mixamorig", "mixamo", "bip", "biped", "cc", "base", "def", "b", "bn", "jnt", "sk",
      "skel", "armature", "rig"};
  return std::find(words.begin(), words.end(), word) != words.end();
}

// Words that make a bone a helper rather than the joint itself.
bool is_helper_word(std::string_view word) {
  static const std::array<std::string_view, 26> words = {
      "twist", "roll", "end", "nub", "tip", "top", "ik", "fk", "pole", "target", "ctrl",
      "control", "mch", "org", "helper", "null", "site", "share", "aux", "corrective",
      "proxy", "goal", "effector", "socket", "tweak", "dummy"};
  return std::find(words.begin(), words.end(), word) != words.end();
}

bool is_side_word(std::string_view word, NameSide& side) {
  if (word == "l" || word == "left" || word == "lft") return side = NameSide::left, true;
  if (word == "r" || word == "right" || word == "rt" || word == "rgt") return side = NameSide::right, true;
  return false;
}

bool is_part_word(std::string_view word) {
  for (const auto& entry : part_table()) {
    if (std::find(entry.words.begin(), entry.words.end(), word) != entry.words.end()) return true;
  }
  return false;
}

bool is_number(std::string_view word) {
  return !word.empty() && std::all_of(word.begin(), word.end(),
                                      [](unsigned char c) { return std::isdigit(c) != 0; });
}

}  // namespace

std::vector<std::string> split_joint_name(std::string_view name) {
  const auto cut = name.find_last_of(":|");
  if (cut != std::string_view::npos) name.remove_prefix(cut + 1);
  std::vector<std::string> words;
  std::string word;
  auto flush = [&] {
    if (!word.empty()) words.push_back(std::move(word));
    word.clear();
  };
  auto kind = [](unsigned char c) {
    return std::isdigit(c) ? 0 : std::islower(c) ? 1 : std::isupper(c) ? 2 : 3;
  };
  for (std::size_t i = 0; i < name.size(); ++i) {
    const auto c = static_cast<unsigned char>(name[i]);
    const int k = kind(c);
    if (k == 3) {  // punctuation, spaces and anything not ASCII alphanumeric
      flush();
      continue;
    }
    if (!word.empty()) {
      const int prev = kind(static_cast<unsigned char>(name[i - 1]));  // before lower-casing
      const bool next_lower =
          i + 1 < name.size() && kind(static_cast<unsigned char>(name[i + 1])) == 1;
      // Digits apart from letters; "ForeArm" at the capital; "HTMLFile" before "File".
      if ((prev == 0) != (k == 0) || (prev == 1 && k == 2) || (prev == 2 && k == 2 && next_lower)) {
        flush();
      }
    }
    word.push_back(static_cast<char>(std::tolower(c)));
  }
  flush();
  return words;
}

std::size_t shared_name_prefix(const std::vector<std::string_view>& names) {
  std::optional<std::string_view> shared;
  int counted = 0;
  for (const std::string_view name : names) {
    if (!name.empty() && name.front() == '<') continue;
    ++counted;
    if (!shared) {
      shared = name;
      continue;
    }
    std::size_t n = 0;
    while (n < shared->size() && n < name.size() && (*shared)[n] == name[n]) ++n;
    shared = shared->substr(0, n);
  }
  if (!shared || counted < 3) return 0;
  const std::size_t cut = shared->find_last_of("_:|.- ");
  return cut == std::string_view::npos ? 0 : cut + 1;
}

JointName parse_joint_name(std::string_view name) {
  JointName out;
  auto words = split_joint_name(name);
  std::size_t first = 0;
  while (first < words.size() && (is_prefix_word(words[first]) || is_number(words[first]))) ++first;
  std::vector<std::string> part_words;
  for (std::size_t i = first; i < words.size(); ++i) {
    std::string word = words[i];
    if (is_number(word)) continue;
    out.words.push_back(word);
    NameSide side = NameSide::none;
    if (is_side_word(word, side)) {
      if (out.side == NameSide::none) out.side = side;
      continue;
    }
    if (is_helper_word(word)) {
      out.helper = true;
      continue;
    }
    // A side glued on the front: CMU's "lfemur", "rhumerus"; "leftarm".
    for (const std::string_view glued : {"left", "right", "l", "r"}) {
      if (word.size() > glued.size() + 2 && word.starts_with(glued) &&
          is_part_word(std::string_view(word).substr(glued.size()))) {
        is_side_word(glued, out.side);
        word.erase(0, glued.size());
        break;
      }
    }
    part_words.push_back(word);
  }
  for (const auto& w : part_words) out.part_word += w;
  for (const auto& entry : part_table()) {
    if (std::find(entry.words.begin(), entry.words.end(), out.part_word) == entry.words.end()) continue;
    if (entry.part == BodyPart::root && out.part_word == "hip" && out.side != NameSide::none) continue;
    if (is_sided_only(out.part_word) && out.side == NameSide::none) continue;
    out.part = entry.part;
    break;
  }
  return out;
}

std::string_view body_part_name(BodyPart part) {
  switch (part) {
    case BodyPart::none: return "none";
    case BodyPart::root: return "hips";
    case BodyPart::spine: return "spine";
    case BodyPart::neck: return "neck";
    case BodyPart::head: return "head";
    case BodyPart::clavicle: return "clavicle";
    case BodyPart::upper_arm: return "upper arm";
    case BodyPart::forearm: return "forearm";
    case BodyPart::hand: return "hand";
    case BodyPart::thigh: return "thigh";
    case BodyPart::shin: return "shin";
    case BodyPart::foot: return "foot";
    case BodyPart::toe: return "toe";
  }
  return "none";
}

const std::vector<std::string_view>& body_part_synonyms(BodyPart part) {
  static const std::vector<std::string_view> empty;
  for (const auto& entry : part_table()) {
    if (entry.part == part) return entry.words;
  }
  return empty;
}

int edit_distance(std::string_view a, std::string_view b) {
  std::vector<int> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= a.size(); ++i) {
    int diagonal = row[0];
    row[0] = static_cast<int>(i);
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const int up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace ps
