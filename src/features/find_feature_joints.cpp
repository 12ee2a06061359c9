// Finding the 14 feature joints of any humanoid rig: names first (parse_joint_name),
// chosen along the limb chains, sides the names do not give from the rest pose, the
// rest from the topology, a user mapping above all.
#include <algorithm>
#include <optional>
#include <vector>

#include "features/body_features.hpp"
#include "features/feature_joints.hpp"
#include "features/joint_names.hpp"

namespace ps {

namespace {

struct LimbParts {
  BodyPart upper, middle, end;
  FeatureJoint joints[2][3];  // [left, right][upper, middle, end]
};

constexpr LimbParts kArms = {BodyPart::upper_arm, BodyPart::forearm, BodyPart::hand,
                             {{FeatureJoint::left_shoulder, FeatureJoint::left_elbow, FeatureJoint::left_hand},
                              {FeatureJoint::right_shoulder, FeatureJoint::right_elbow, FeatureJoint::right_hand}}};
constexpr LimbParts kLegs = {BodyPart::thigh, BodyPart::shin, BodyPart::foot,
                             {{FeatureJoint::left_hip, FeatureJoint::left_knee, FeatureJoint::left_foot},
                              {FeatureJoint::right_hip, FeatureJoint::right_knee, FeatureJoint::right_foot}}};

std::string side_word(NameSide side) {
  return side == NameSide::left ? "left " : side == NameSide::right ? "right " : "";
}

class Finder {
 public:
  explicit Finder(const Skeleton& s) : s_(s), names_(s.size()), depth_(s.size(), 0) {
    // A prefix every joint shares (an exporter's armature name) says nothing of parts.
    std::vector<std::string_view> all(static_cast<std::size_t>(s.size()));
    for (int j = 0; j < s.size(); ++j) all[static_cast<std::size_t>(j)] = s.joint_name(j);
    const std::size_t prefix = shared_name_prefix(all);
    for (int j = 0; j < s.size(); ++j) {
      const std::string_view full = s.joint_name(j);
      names_[j] = parse_joint_name(full.size() > prefix && full.front() != '<' ? full.substr(prefix) : full);
      depth_[j] = s.parent(j) < 0 ? 0 : depth_[s.parent(j)] + 1;  // parents come first
    }
  }

  const JointName& name(int j) const { return names_[j]; }

  std::string by_name(int j) const {
    return fmt::format("name '{}' ({}{})", s_.joint_name(j), side_word(names_[j].side),
                       body_part_name(names_[j].part));
  }

  bool matches(int j, BodyPart part, NameSide side) const {
    return !s_.is_end_site(j) && names_[j].part == part && names_[j].side == side;
  }

  bool is_ancestor(int ancestor, int j) const {
    for (int p = s_.parent(j); p >= 0; p = s_.parent(p)) {
      if (p == ancestor) return true;
    }
    return false;
  }

  // The first joint of a run of joints named alike (Rigify's thigh.L, thigh.L.001; not
  // its shoulder.L above upper_arm.L, though both are upper-arm words).
  int top_of_run(int j) const {
    for (int p = s_.parent(j); p >= 0 && names_[p].part == names_[j].part &&
                               names_[p].part_word == names_[j].part_word &&
                               names_[p].side == names_[j].side;
         p = s_.parent(p)) {
      j = p;
    }
    return j;
  }

  // Joints of a part and side, helpers only when there is nothing else, each the top
  // of its run, shallowest first. Priority among synonyms breaks ties of depth.
  std::vector<int> candidates(BodyPart part, NameSide side) const {
    std::vector<int> plain, helpers;
    for (int j = 0; j < s_.size(); ++j) {
      if (!matches(j, part, side) || top_of_run(j) != j) continue;
      (names_[j].helper ? helpers : plain).push_back(j);
    }
    auto& found = plain.empty() ? helpers : plain;
    const auto& synonyms = body_part_synonyms(part);
    auto rank = [&](int j) {
      return std::find(synonyms.begin(), synonyms.end(), names_[j].part_word) - synonyms.begin();
    };
    std::stable_sort(found.begin(), found.end(), [&](int a, int b) {
      return depth_[a] != depth_[b] ? depth_[a] < depth_[b] : rank(a) < rank(b);
    });
    return found;
  }

  std::optional<int> nearest_ancestor(int j, BodyPart part, NameSide side) const {
    std::optional<int> helper;
    for (int p = s_.parent(j); p >= 0; p = s_.parent(p)) {
      if (!matches(p, part, side)) continue;
      if (!names_[p].helper) return top_of_run(p);
      if (!helper) helper = top_of_run(p);
    }
    return helper;
  }

  std::optional<int> nearest_descendant(int j, BodyPart part, NameSide side) const {
    std::optional<int> best, helper;
    for (int k = j + 1; k < s_.size() && depth_[k] > depth_[j]; ++k) {  // j's subtree
      if (!matches(k, part, side)) continue;
      auto& slot = names_[k].helper ? helper : best;
      if (!slot || depth_[k] < depth_[*slot]) slot = k;
    }
    return best ? best : helper;
  }

  // The child of `upper` on the way down to `end` (after upper's own run).
  std::optional<int> between(int upper, int end) const {
    std::vector<int> path;
    for (int p = s_.parent(end); p >= 0 && p != upper; p = s_.parent(p)) path.push_back(p);
    std::reverse(path.begin(), path.end());
    for (const int j : path) {
      if (names_[j].part_word == names_[upper].part_word || names_[j].helper) continue;
      return j;
    }
    return std::nullopt;
  }

  std::optional<int> first_child(int j) const {
    for (int k = j + 1; k < s_.size() && depth_[k] > depth_[j]; ++k) {
      if (s_.parent(k) == j && !s_.is_end_site(k)) return k;
    }
    return std::nullopt;
  }

  std::optional<int> common_ancestor(int a, int b) const {
    for (int p = a; p >= 0; p = s_.parent(p)) {
      if (p == b || is_ancestor(p, b)) return p;
    }
    return std::nullopt;
  }

  int children_count(int j) const {
    int count = 0;
    for (int k = j + 1; k < s_.size() && depth_[k] > depth_[j]; ++k) {
      if (s_.parent(k) == j && !s_.is_end_site(k)) ++count;
    }
    return count;
  }

 private:
  const Skeleton& s_;
  std::vector<JointName> names_;
  std::vector<int> depth_;
};

struct Found {
  std::optional<int> joint;
  std::string how;
};

// One limb from its middle joint (forearm, shin): the upper part nearest above it and
// the end nearest below, by name; failing names, the topology fills one gap.
std::array<Found, 3> limb_from_middle(const Finder& f, const Skeleton& s, const LimbParts& parts,
                                      NameSide side, int middle) {
  std::array<Found, 3> out;
  out[1] = {middle, f.by_name(middle)};
  if (auto upper = f.nearest_ancestor(middle, parts.upper, side)) {
    out[0] = {*upper, f.by_name(*upper)};
  } else if (s.parent(middle) >= 0) {
    out[0] = {s.parent(middle), fmt::format("topology: the parent of '{}'", s.joint_name(middle))};
  }
  if (auto end = f.nearest_descendant(middle, parts.end, side)) {
    out[2] = {*end, f.by_name(*end)};
  } else {
    int last = middle;  // below the middle's own run
    while (auto child = f.first_child(last)) {
      if (f.name(*child).part_word != f.name(last).part_word) {
        out[2] = {*child, fmt::format("topology: the child of '{}'", s.joint_name(last))};
        break;
      }
      last = *child;
    }
  }
  return out;
}

// One limb from its end (hand, foot) when no middle has a name: an upper part above
// it and the joint between them; empty when there is no such upper part.
std::optional<std::array<Found, 3>> limb_from_end(const Finder& f, const Skeleton& s, const LimbParts& parts,
                                                  NameSide side, int end) {
  const auto upper = f.nearest_ancestor(end, parts.upper, side);
  if (!upper) return std::nullopt;
  const auto middle = f.between(*upper, end);
  if (!middle) return std::nullopt;
  return std::array<Found, 3>{Found{*upper, f.by_name(*upper)},
                              Found{*middle, fmt::format("topology: between '{}' and '{}'",
                                                         s.joint_name(*upper), s.joint_name(end))},
                              Found{end, f.by_name(end)}};
}

// One limb of a side: from the first middle by name, else from an end by name.
std::array<Found, 3> find_limb(const Finder& f, const Skeleton& s, const LimbParts& parts,
                               NameSide side) {
  const auto middles = f.candidates(parts.middle, side);
  if (!middles.empty()) return limb_from_middle(f, s, parts, side, middles.front());
  for (const int end : f.candidates(parts.end, side)) {
    if (auto chain = limb_from_end(f, s, parts, side, end)) return *chain;
  }
  return {};
}

bool complete(const std::array<Found, 3>& chain) {
  return chain[0].joint && chain[1].joint && chain[2].joint;
}

// Exactly two whole limb chains whose names say no side ("Thigh1", "Thigh2"), neither
// inside the other; empty when there are not exactly two.
std::optional<std::array<std::array<Found, 3>, 2>> unsided_pair(const Finder& f, const Skeleton& s,
                                                                const LimbParts& parts) {
  std::vector<std::array<Found, 3>> chains;
  auto add = [&](const std::array<Found, 3>& chain) {
    if (!complete(chain)) return;
    for (const auto& other : chains) {
      for (const auto& a : chain) {
        for (const auto& b : other) {
          if (*a.joint == *b.joint || f.is_ancestor(*a.joint, *b.joint) || f.is_ancestor(*b.joint, *a.joint)) return;
        }
      }
    }
    chains.push_back(chain);
  };
  for (const int middle : f.candidates(parts.middle, NameSide::none)) {
    add(limb_from_middle(f, s, parts, NameSide::none, middle));
  }
  if (chains.size() < 2) {
    for (const int end : f.candidates(parts.end, NameSide::none)) {
      if (auto chain = limb_from_end(f, s, parts, NameSide::none, end)) add(*chain);
    }
  }
  if (chains.size() != 2) return std::nullopt;
  return std::array<std::array<Found, 3>, 2>{chains[0], chains[1]};
}

// The first child of `joint`, an end site too (a foot's toe tip), if any.
std::optional<int> any_child(const Skeleton& s, int joint) {
  for (int k = joint + 1; k < s.size(); ++k) {
    if (s.parent(k) == joint) return k;
  }
  return std::nullopt;
}

// Limbs whose names give no side ("Thigh1" and "Thigh2") are told apart where they
// are at rest: against the left of the limbs whose names gave both sides, else, for
// legs, the left of a body whose toes point forward (a foot's child lies ahead of it,
// the hips above the feet). A pair neither tells apart, or that lies on one line (a
// rest pose that does not stand), is left unfound, for the missing-joint error.
void sides_by_geometry(const Finder& f, const Skeleton& s, std::array<Found, kFeatureJointCount>& found) {
  auto index = [](FeatureJoint joint) { return static_cast<int>(joint); };
  auto found_side = [&](const LimbParts& limb, int side) {
    return std::all_of(std::begin(limb.joints[side]), std::end(limb.joints[side]),
                       [&](FeatureJoint j) { return found[index(j)].joint.has_value(); });
  };
  auto any_side = [&](const LimbParts& limb, int side) {
    return std::any_of(std::begin(limb.joints[side]), std::end(limb.joints[side]),
                       [&](FeatureJoint j) { return found[index(j)].joint.has_value(); });
  };
  const auto rest = s.rest_positions_m();
  auto top_of = [&](const LimbParts& limb, int side) { return rest[*found[index(limb.joints[side][0])].joint]; };
  std::optional<Vec3> left;
  std::string cue;
  for (const auto* limb : {&kLegs, &kArms}) {
    if (found_side(*limb, 0) && found_side(*limb, 1)) {
      left = top_of(*limb, 0) - top_of(*limb, 1);
      cue = fmt::format("the side of the {} named left", limb == &kLegs ? "legs" : "arms");
      break;
    }
  }
  for (const auto* limb : {&kLegs, &kArms}) {
    if (any_side(*limb, 0) || any_side(*limb, 1)) continue;
    const auto pair = unsided_pair(f, s, *limb);
    if (!pair) continue;
    const Vec3 across = rest[*(*pair)[0][0].joint] - rest[*(*pair)[1][0].joint];
    std::optional<Vec3> axis = left;
    std::string why = cue;
    if (!axis && limb == &kLegs) {
      const Vec3 up = 0.5 * (rest[*(*pair)[0][0].joint] + rest[*(*pair)[1][0].joint]) -
                      0.5 * (rest[*(*pair)[0][2].joint] + rest[*(*pair)[1][2].joint]);
      Vec3 forward[2];
      bool toes = up.norm() > 1e-6;
      for (int c = 0; c < 2 && toes; ++c) {
        const int foot = *(*pair)[c][2].joint;
        const auto toe = any_child(s, foot);
        forward[c] = toe ? along_ground(rest[*toe] - rest[foot], up.normalized()) : Vec3::Zero();
        toes = forward[c].norm() > 1e-6;
      }
      if (toes && forward[0].normalized().dot(forward[1].normalized()) > 0.5) {
        axis = up.normalized().cross((forward[0].normalized() + forward[1].normalized()).normalized());
        why = "the toes point forward";
      }
    }
    if (!axis || !(axis->norm() > 1e-9)) continue;
    const double apart = across.dot(axis->normalized());
    if (!(std::abs(apart) > 0.25 * across.norm())) continue;
    const int left_chain = apart > 0 ? 0 : 1;
    for (int side = 0; side < 2; ++side) {
      const auto& chain = (*pair)[side == 0 ? left_chain : 1 - left_chain];
      for (int k = 0; k < 3; ++k) {
        found[index(limb->joints[side][k])] = {
            chain[k].joint, fmt::format("{}, {} by geometry ({})", chain[k].how, side == 0 ? "left" : "right", why)};
      }
    }
    if (!left) {
      left = top_of(*limb, 0) - top_of(*limb, 1);
      cue = fmt::format("the side of the {} found left", limb == &kLegs ? "legs" : "arms");
    }
  }
}

// The joints whose names are nearest to what a feature joint is called, for the error.
std::string nearest_names(const Finder& f, const Skeleton& s, std::string_view feature, BodyPart part,
                          const std::vector<char>& used) {
  std::vector<std::pair<int, int>> scored;  // (distance, joint)
  const auto& synonyms = body_part_synonyms(part);
  for (int j = 0; j < s.size(); ++j) {
    if (s.is_end_site(j) || used[j]) continue;
    const JointName& name = f.name(j);
    std::string joined;
    for (const auto& w : name.words) joined += w;
    int best = edit_distance(joined, std::string(feature));
    for (const auto synonym : synonyms) {
      best = std::min(best, edit_distance(name.part_word, synonym));
    }
    scored.emplace_back(best, j);
  }
  std::stable_sort(scored.begin(), scored.end());
  std::vector<std::string> names;
  for (std::size_t i = 0; i < scored.size() && i < 3; ++i) {
    names.push_back(fmt::format("'{}'", s.joint_name(scored[i].second)));
  }
  return fmt::format("{}", fmt::join(names, ", "));
}

BodyPart part_of(FeatureJoint joint) {
  switch (joint) {
    case FeatureJoint::neck: return BodyPart::neck;
    case FeatureJoint::head: return BodyPart::head;
    case FeatureJoint::left_shoulder: case FeatureJoint::right_shoulder: return BodyPart::upper_arm;
    case FeatureJoint::left_elbow: case FeatureJoint::right_elbow: return BodyPart::forearm;
    case FeatureJoint::left_hand: case FeatureJoint::right_hand: return BodyPart::hand;
    case FeatureJoint::left_hip: case FeatureJoint::right_hip: return BodyPart::thigh;
    case FeatureJoint::left_knee: case FeatureJoint::right_knee: return BodyPart::shin;
    case FeatureJoint::left_foot: case FeatureJoint::right_foot: return BodyPart::foot;
  }
  return BodyPart::none;
}

}  // namespace

Expected<FeatureJointMap> map_feature_joints(const Skeleton& skeleton, const JointMapping* mapping) {
  const Finder f(skeleton);
  std::array<Found, kFeatureJointCount> found;
  Found root;
  auto index = [](FeatureJoint joint) { return static_cast<int>(joint); };

  for (const auto* limb : {&kArms, &kLegs}) {
    for (int side = 0; side < 2; ++side) {
      const auto chain = find_limb(f, skeleton, *limb, side == 0 ? NameSide::left : NameSide::right);
      for (int k = 0; k < 3; ++k) found[index(limb->joints[side][k])] = chain[k];
    }
  }
  sides_by_geometry(f, skeleton, found);
  const auto& neck_names = f.candidates(BodyPart::neck, NameSide::none);
  if (!neck_names.empty()) {
    found[index(FeatureJoint::neck)] = {neck_names.front(), f.by_name(neck_names.front())};
  }
  for (const int head : f.candidates(BodyPart::head, NameSide::none)) {
    const auto& neck = found[index(FeatureJoint::neck)].joint;
    if (!neck || f.is_ancestor(*neck, head)) {
      found[index(FeatureJoint::head)] = {head, f.by_name(head)};
      break;
    }
  }
  for (const int r : f.candidates(BodyPart::root, NameSide::none)) {
    root = {r, f.by_name(r)};
    break;
  }

  // User mapping: above everything found.
  if (mapping != nullptr) {
    for (const auto& [key, joint_name] : *mapping) {
      const auto joint = skeleton.find(joint_name);
      if (!joint) {
        return make_error(ErrorKind::unsupported,
                          "the joint mapping names '{}' for {}, but the skeleton has no such joint",
                          joint_name, key);
      }
      Found user{*joint, fmt::format("mapping file ('{}')", joint_name)};
      if (key == "root") {
        root = user;
        continue;
      }
      for (int k = 0; k < kFeatureJointCount; ++k) {
        if (feature_joint_name(k) == key) found[k] = user;
      }
    }
  }

  // Topology: the neck is the chest's child that leads to neither arm (Rigify's
  // spine.004); the head the end of the neck's unbranched chain.
  const auto& l_shoulder = found[index(FeatureJoint::left_shoulder)].joint;
  const auto& r_shoulder = found[index(FeatureJoint::right_shoulder)].joint;
  if (!found[index(FeatureJoint::neck)].joint && l_shoulder && r_shoulder) {
    if (const auto chest = f.common_ancestor(*l_shoulder, *r_shoulder)) {
      for (int j = 0; j < skeleton.size(); ++j) {
        if (skeleton.parent(j) != *chest || skeleton.is_end_site(j) || j == *l_shoulder ||
            j == *r_shoulder || f.is_ancestor(j, *l_shoulder) || f.is_ancestor(j, *r_shoulder)) {
          continue;
        }
        found[index(FeatureJoint::neck)] = {
            j, fmt::format("topology: the child of '{}' that leads to neither arm",
                           skeleton.joint_name(*chest))};
        break;
      }
    }
  }
  const auto neck = found[index(FeatureJoint::neck)].joint;
  if (!found[index(FeatureJoint::head)].joint && neck) {
    int last = *neck;
    while (f.children_count(last) == 1) {
      const int child = *f.first_child(last);
      if (f.name(child).helper) break;
      last = child;
    }
    if (last != *neck) {
      found[index(FeatureJoint::head)] = {
          last, fmt::format("topology: the end of the chain above '{}'", skeleton.joint_name(*neck))};
    }
  }
  if (!root.joint) {
    const auto& l_hip = found[index(FeatureJoint::left_hip)].joint;
    const auto& r_hip = found[index(FeatureJoint::right_hip)].joint;
    const auto meet = l_hip && r_hip ? f.common_ancestor(*l_hip, *r_hip) : std::nullopt;
    root = meet ? Found{*meet, "topology: where the legs meet"}
                : Found{0, "the skeleton's root (no hips or pelvis by name)"};
  }

  std::vector<std::string> missing;
  std::vector<char> used(skeleton.size(), 0);
  used[*root.joint] = 1;
  for (const auto& x : found) {
    if (x.joint) used[*x.joint] = 1;
  }
  for (int k = 0; k < kFeatureJointCount; ++k) {
    if (found[k].joint || k == index(FeatureJoint::head)) continue;
    missing.push_back(fmt::format("{} (nearest: {})", feature_joint_name(k),
                                  nearest_names(f, skeleton, feature_joint_name(k),
                                                part_of(static_cast<FeatureJoint>(k)), used)));
  }
  if (!missing.empty()) {
    return make_error(
        ErrorKind::unsupported,
        "skeleton '{}' is not a humanoid puppetsearch can read: no joint for {}. Map them in "
        "a JSON file, e.g. {{\"{}\": \"<joint name>\"}}, and pass it with --map FILE",
        skeleton.name(), fmt::join(missing, "; "),
        feature_joint_name(static_cast<int>(std::find_if(found.begin(), found.end(),
                                                         [](const Found& x) { return !x.joint; }) -
                                            found.begin())));
  }

  // The limbs must be four distinct chains, none inside another.
  const FeatureJoint limb_tops[] = {FeatureJoint::left_shoulder, FeatureJoint::right_shoulder,
                                    FeatureJoint::left_hip, FeatureJoint::right_hip};
  for (int k = 0; k < kFeatureJointCount; ++k) {
    for (int other = k + 1; other < kFeatureJointCount; ++other) {
      if (other == index(FeatureJoint::head)) continue;
      if (*found[k].joint == *found[other].joint) {
        return make_error(ErrorKind::unsupported,
                          "skeleton '{}' is not a humanoid puppetsearch can read: '{}' was found "
                          "for both {} and {}; map them with --map FILE",
                          skeleton.name(), skeleton.joint_name(*found[k].joint),
                          feature_joint_name(k), feature_joint_name(other));
      }
    }
  }
  for (const auto top : limb_tops) {
    for (const auto other : limb_tops) {
      const int a = *found[index(top)].joint, b = *found[index(other)].joint;
      if (a != b && f.is_ancestor(a, b)) {
        return make_error(ErrorKind::unsupported,
                          "skeleton '{}' is not a humanoid puppetsearch can read: the {} ('{}') "
                          "hangs below the {} ('{}'); map the limbs with --map FILE",
                          skeleton.name(), feature_joint_name(other), skeleton.joint_name(b),
                          feature_joint_name(top), skeleton.joint_name(a));
      }
    }
  }

  FeatureJointMap map;
  map.root = *root.joint;
  map.root_found_by = root.how;
  for (int k = 0; k < kFeatureJointCount; ++k) {
    if (found[k].joint) {
      map.joints[k] = *found[k].joint;
      map.found_by[k] = found[k].how;
    }
  }
  if (!found[index(FeatureJoint::head)].joint) {
    map.joints[index(FeatureJoint::head)] = map.joints[index(FeatureJoint::neck)];
    map.head_is_neck = true;
    map.found_by[index(FeatureJoint::head)] = "the neck's position (no head joint)";
  }
  return map;
}

}  // namespace ps
