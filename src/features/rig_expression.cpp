#include "features/rig_expression.hpp"

#include <cmath>

#include "features/body_features.hpp"

namespace ps {

namespace {

constexpr double kPi = 3.14159265358979323846;

Quat about(const Vec3& axis, double degrees) {
  return Quat(Eigen::AngleAxisd(degrees * kPi / 180.0, axis.normalized()));
}

// The clip on a skeleton with each joint's offset replaced by offset(j).
template <typename Offset>
Clip with_offsets(const Clip& clip, Offset offset) {
  const Skeleton& s = *clip.skeleton;
  RawSkeleton raw;
  raw.name = s.name();
  for (int j = 0; j < s.size(); ++j) raw.add(s.joint_name(j), s.parent(j), offset(j), s.is_end_site(j));
  Clip out = clip;
  // The joints are already in depth-first order, so the build keeps their numbers.
  out.skeleton = std::make_shared<const Skeleton>(Skeleton::build(raw).value());
  return out;
}

}  // namespace

Clip with_joint_frames(const Clip& clip, std::span<const Quat> change) {
  const Skeleton& s = *clip.skeleton;
  auto parent_change = [&](int j) { return s.parent(j) < 0 ? Quat::Identity() : change[s.parent(j)]; };
  Clip out = with_offsets(clip, [&](int j) { return Vec3(parent_change(j).conjugate() * s.offset_m(j)); });
  const int n = s.size();
  for (int f = 0; f < clip.frames; ++f) {
    for (int j = 0; j < n; ++j) {
      Quat& q = out.rotations[static_cast<std::size_t>(f) * n + j];
      q = s.is_end_site(j) ? Quat::Identity() : (parent_change(j).conjugate() * q * change[j]).normalized();
    }
    for (std::size_t t = 0; t < clip.translated_joints.size(); ++t) {
      Vec3& v = out.translations[static_cast<std::size_t>(f) * clip.translated_joints.size() + t];
      v = parent_change(clip.translated_joints[t]).conjugate() * v;
    }
  }
  return out;
}

Clip turned_world(const Clip& clip, const Quat& world) {
  Clip out = with_offsets(clip, [&](int j) { return Vec3(world * clip.skeleton->offset_m(j)); });
  for (Quat& q : out.rotations) q = (world * q * world.conjugate()).normalized();
  for (Vec3& v : out.translations) v = world * v;
  return out;
}

Clip scaled_lengths(const Clip& clip, double factor) {
  Clip out = with_offsets(clip, [&](int j) { return Vec3(factor * clip.skeleton->offset_m(j)); });
  for (Vec3& v : out.translations) v *= factor;
  return out;
}

Expected<std::vector<Quat>> a_pose_frames(const Skeleton& skeleton, const JointMapping* mapping) {
  auto shared = std::make_shared<const Skeleton>(skeleton);
  auto extractor = FeatureExtractor::create(shared, mapping);
  if (!extractor) return extractor.take_error();
  if (!extractor->rest_stands()) {
    return make_error(ErrorKind::unsupported, "skeleton '{}': its rest pose does not stand, so its arms have no down",
                      skeleton.name());
  }
  const Vec3 down = -extractor->rest_up();
  const auto rest = skeleton.rest_positions_m();
  const auto& joints = extractor->joint_map().joints;
  auto at = [&](FeatureJoint f) { return joints[static_cast<int>(f)]; };
  std::vector<Quat> change(skeleton.size(), Quat::Identity());
  const std::pair<FeatureJoint, FeatureJoint> segments[] = {
      {FeatureJoint::left_shoulder, FeatureJoint::left_elbow}, {FeatureJoint::left_elbow, FeatureJoint::left_hand},
      {FeatureJoint::right_shoulder, FeatureJoint::right_elbow}, {FeatureJoint::right_elbow, FeatureJoint::right_hand}};
  for (const auto& [from, to] : segments) {
    const Vec3 bone = rest[at(to)] - rest[at(from)];
    const Vec3 axis = bone.cross(down);
    if (!(axis.norm() > 1e-9 * bone.norm())) continue;  // already pointing down
    // C^-1 turns the bone (its children's offsets) 45 degrees towards down.
    change[at(from)] = about(axis, -45.0);
  }
  return change;
}

std::vector<Quat> along_x_frames(const Skeleton& skeleton, double twist_step_deg) {
  std::vector<Quat> change(skeleton.size(), Quat::Identity());
  for (int j = 0; j < skeleton.size(); ++j) {
    for (int k = j + 1; k < skeleton.size(); ++k) {
      if (skeleton.parent(k) != j || !(skeleton.offset_m(k).norm() > 1e-9)) continue;
      change[j] = Quat::FromTwoVectors(Vec3::UnitX(), skeleton.offset_m(k)) * about(Vec3::UnitX(), twist_step_deg * j);
      break;
    }
  }
  return change;
}

std::optional<RestChoice> parse_rest_choice(std::string_view text) {
  if (text == "as-is") return RestChoice::as_is;
  if (text == "a-pose") return RestChoice::a_pose;
  if (text == "along-x") return RestChoice::along_x;
  return std::nullopt;
}

std::optional<UpChoice> parse_up_choice(std::string_view text) {
  if (text == "y") return UpChoice::y;
  if (text == "z") return UpChoice::z;
  return std::nullopt;
}

std::optional<double> parse_length_unit(std::string_view text) {
  if (text == "m") return 1.0;
  if (text == "cm") return 0.01;
  if (text == "mm") return 0.001;
  if (text == "inch") return 0.0254;
  return std::nullopt;
}

Expected<Clip> re_express(const Clip& clip, RestChoice rest, UpChoice up, const JointMapping* mapping) {
  Clip out = clip;
  if (rest == RestChoice::a_pose) {
    auto change = a_pose_frames(*clip.skeleton, mapping);
    if (!change) return change.take_error();
    out = with_joint_frames(clip, *change);
  } else if (rest == RestChoice::along_x) {
    out = with_joint_frames(clip, along_x_frames(*clip.skeleton));
  }
  if (up == UpChoice::z) out = turned_world(out, about(Vec3::UnitX(), 90.0));
  if (auto valid = out.validate(); !valid) return valid.take_error();
  return out;
}

}  // namespace ps
