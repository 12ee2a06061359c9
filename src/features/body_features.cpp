#include "features/body_features.hpp"

#include <optional>

#include <algorithm>
#include <cmath>

#include "skeleton/kinematics.hpp"

namespace ps {

namespace {

Mat3 rows_of(const Vec3& x, const Vec3& y, const Vec3& z) {
  Mat3 body_R_world;
  body_R_world.row(0) = x.transpose();
  body_R_world.row(1) = y.transpose();
  body_R_world.row(2) = z.transpose();
  return body_R_world;
}

// Any unit vector perpendicular to `up`.
Vec3 perpendicular(const Vec3& up) {
  const Vec3 a = std::abs(up.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitZ();
  return along_ground(a, up).normalized();
}

}  // namespace

Vec3 snap_to_axis(const Vec3& direction) {
  const double length = direction.norm();
  if (!(length > 1e-12)) return Vec3::UnitY();
  const Vec3 unit = direction / length;
  int axis = 0;
  unit.cwiseAbs().maxCoeff(&axis);
  if (std::abs(unit[axis]) < std::cos(25.0 * 3.14159265358979323846 / 180.0)) return unit;
  Vec3 snapped = Vec3::Zero();
  snapped[axis] = unit[axis] > 0 ? 1.0 : -1.0;
  return snapped;
}

std::optional<Mat3> pelvis_basis(const Vec3& root, const Vec3& left_hip, const Vec3& right_hip,
                                 double up_sign) {
  const Vec3 hips = left_hip - right_hip;
  const double width = hips.norm();
  if (!(width > 1e-9)) return std::nullopt;
  const Vec3 across = hips / width;
  Vec3 up = root - 0.5 * (left_hip + right_hip);
  up -= up.dot(across) * across;
  if (!(up.norm() > 0.2 * width)) return std::nullopt;
  up *= up_sign / up.norm();
  Mat3 basis;
  basis << across, up, across.cross(up);
  return basis;
}

Mat3 body_frame_from_positions(const BodyPoints& p, const PelvisFacing& pelvis, const Vec3& up,
                               const Vec3& previous_left) {
  // Facing the pelvis's way, carried by the pelvis's own basis as the root's rotation
  // carries the rest forward: it keeps its heading when the pelvis rolls or pitches,
  // where the hips' line alone swings (a dancer's high kick).
  if (const auto basis = pelvis_basis(p.root, p.left_hip, p.right_hip, pelvis.up_sign)) {
    const Vec3 ground = along_ground(*basis * pelvis.facing, up);
    if (ground.norm() > 0.2) {
      const Vec3 z = ground.normalized();
      return rows_of(up.cross(z), up, z);
    }
  }
  // No pelvis to speak of (the root on the hips' line), or it faces straight up or
  // down: the hips' left, then the shoulders', then the previous frame's.
  // A pair stands on end when its ground part is under a quarter of its length.
  auto level = [&](const Vec3& pair, Vec3& out) {
    const Vec3 ground = along_ground(pair, up);
    if (!(ground.norm() > 0.25 * pair.norm()) || !(ground.norm() > 1e-9)) return false;
    out = ground.normalized();
    return true;
  };
  Vec3 x;
  if (!level(p.left_hip - p.right_hip, x) && !level(p.left_shoulder - p.right_shoulder, x) &&
      !level(previous_left, x)) {
    x = perpendicular(up);
  }
  return rows_of(x, up, x.cross(up));
}

PelvisFacing pelvis_facing_at_rest(const Vec3& root, const Vec3& left_hip, const Vec3& right_hip, const Vec3& up) {
  PelvisFacing pelvis;
  pelvis.up_sign = (root - 0.5 * (left_hip + right_hip)).dot(up) < 0.0 ? -1.0 : 1.0;
  const Vec3 left = along_ground(left_hip - right_hip, up);
  if (!(left.norm() > 1e-9)) return pelvis;
  if (const auto basis = pelvis_basis(root, left_hip, right_hip, pelvis.up_sign)) {
    pelvis.facing = basis->transpose() * left.normalized().cross(up);
  }
  return pelvis;
}

Expected<FeatureExtractor> FeatureExtractor::create(std::shared_ptr<const Skeleton> skeleton,
                                                    const JointMapping* mapping) {
  auto map = map_feature_joints(*skeleton, mapping);
  if (!map) return map.take_error();
  FeatureExtractor extractor;
  extractor.skeleton_ = std::move(skeleton);
  extractor.map_ = *map;
  const Skeleton& s = *extractor.skeleton_;

  // Rest frame of the root: rest rotations are the identity, so world = root frame.
  // The rest pose stands when the neck is above the feet by most of the length of
  // the bones between them (not so for a rig whose bones all lie along one axis).
  const auto rest = s.rest_positions_m();
  auto at = [&](FeatureJoint joint) { return rest[map->joints[static_cast<int>(joint)]]; };
  auto path_length = [&](FeatureJoint joint) {
    double length = 0;
    for (int j = map->joints[static_cast<int>(joint)]; s.parent(j) >= 0; j = s.parent(j)) {
      length += s.offset_m(j).norm();
    }
    return length;
  };
  const Vec3 standing = at(FeatureJoint::neck) - 0.5 * (at(FeatureJoint::left_foot) + at(FeatureJoint::right_foot));
  extractor.rest_stands_ =
      standing.norm() >= 0.6 * (path_length(FeatureJoint::neck) + path_length(FeatureJoint::left_foot));
  if (extractor.rest_stands_) extractor.rest_up_ = snap_to_axis(standing);
  const Vec3& up = extractor.rest_up_;
  const Vec3 hips = at(FeatureJoint::left_hip) - at(FeatureJoint::right_hip);
  const Vec3 left = along_ground(hips, up);
  if (left.norm() > 1e-9) {
    extractor.rest_left_ = left.normalized();
    extractor.rest_forward_ = extractor.rest_left_.cross(up);
  } else {
    extractor.rest_left_ = perpendicular(up);
    extractor.rest_forward_ = extractor.rest_left_.cross(up);
  }
  // The rest pose's forward in the pelvis's basis, when the rest pose stands and
  // has a pelvis: the heading the features keep is then the root's, for any bone
  // axes, up axis or unit. Otherwise the pelvis faces its own way (left x up), its
  // up taken to be where the root stands from the hips, as on every usual rig.
  if (extractor.rest_stands_) {
    extractor.pelvis_ = pelvis_facing_at_rest(rest[map->root], at(FeatureJoint::left_hip), at(FeatureJoint::right_hip), up);
  }

  std::vector<char> needed(s.size(), 0);
  auto mark = [&](int joint) {
    for (int j = joint; j >= 0 && !needed[j]; j = s.parent(j)) needed[j] = 1;
  };
  mark(map->root);
  for (const int j : map->joints) mark(j);
  extractor.slot_of_joint_.assign(s.size(), -1);
  for (int j = 0; j < s.size(); ++j) {
    if (needed[j]) {
      extractor.slot_of_joint_[j] = static_cast<int>(extractor.needed_.size());
      extractor.needed_.push_back(j);
    }
  }
  return extractor;
}

void FeatureExtractor::run(const Clip& clip, int first, Eigen::Ref<FeatureMatrix> out) const {
  run_frames(clip, first, out, nullptr);
}

void FeatureExtractor::run(const Clip& clip, int first, Eigen::Ref<FeatureMatrix> out,
                           Eigen::Ref<Eigen::MatrixX4f> roots) const {
  run_frames(clip, first, out, &roots);
}

void FeatureExtractor::run_frames(const Clip& clip, int first, Eigen::Ref<FeatureMatrix> out,
                                  Eigen::Ref<Eigen::MatrixX4f>* roots) const {
  const Skeleton& s = *skeleton_;
  const auto parents = s.parents();
  const auto offsets = s.offsets_m();
  const std::size_t count = needed_.size();
  // Scratch on the stack for the usual skeleton sizes; heap only for huge ones.
  constexpr std::size_t kStack = 128;
  Vec3 stack_pos[kStack];
  Quat stack_rot[kStack];
  std::vector<Vec3> heap_pos;
  std::vector<Quat> heap_rot;
  Vec3* pos = stack_pos;
  Quat* rot = stack_rot;
  if (count > kStack) {
    heap_pos.resize(count);
    heap_rot.resize(count);
    pos = heap_pos.data();
    rot = heap_rot.data();
  }
  const int root_slot = slot_of_joint_[map_.root];
  std::array<int, kFeatureJointCount> feature_slots{};
  for (int k = 0; k < kFeatureJointCount; ++k) feature_slots[k] = slot_of_joint_[map_.joints[k]];
  auto slot_of = [&](FeatureJoint joint) { return feature_slots[static_cast<int>(joint)]; };
  const auto [up, pelvis] = clip_body(clip);
  Vec3 previous_left = along_ground(rest_left_, up);

  for (Eigen::Index row = 0; row < out.rows(); ++row) {
    const int frame = first + static_cast<int>(row);
    const auto local = clip.frame_rotations(frame);
    const auto moved = clip.frame_translations(frame);
    std::size_t next_moved = 0;
    for (std::size_t slot = 0; slot < count; ++slot) {
      const int j = needed_[slot];
      while (next_moved < moved.size() && clip.translated_joints[next_moved] < j) ++next_moved;
      const Vec3& offset = (next_moved < moved.size() && clip.translated_joints[next_moved] == j)
                               ? moved[next_moved]
                               : offsets[j];
      const int p = parents[j];
      if (p < 0) {
        pos[slot] = offset;
        rot[slot] = local[j];
      } else {
        const int parent_slot = slot_of_joint_[p];
        pos[slot] = pos[parent_slot] + rot[parent_slot] * offset;
        rot[slot] = rot[parent_slot] * local[j];
      }
    }
    const BodyPoints points{pos[root_slot], pos[slot_of(FeatureJoint::left_hip)],
                            pos[slot_of(FeatureJoint::right_hip)], pos[slot_of(FeatureJoint::left_shoulder)],
                            pos[slot_of(FeatureJoint::right_shoulder)]};
    const Mat3 body_R_world = body_frame_from_positions(points, pelvis, up, previous_left);
    previous_left = body_R_world.row(0).transpose();
    const Vec3 origin = pos[root_slot];
    if (roots != nullptr) {
      // Row 2 of body_R_world is the facing direction (sin h, 0, cos h) in the world.
      const double heading = std::atan2(body_R_world(2, 0), body_R_world(2, 2));
      (*roots)(row, 0) = static_cast<float>(origin.x());
      (*roots)(row, 1) = static_cast<float>(origin.y());
      (*roots)(row, 2) = static_cast<float>(origin.z());
      (*roots)(row, 3) = static_cast<float>(heading);
    }
    float* dst = out.row(row).data();
    for (int k = 0; k < kFeatureJointCount; ++k) {
      const Vec3 p = body_R_world * (pos[feature_slots[k]] - origin);
      dst[3 * k + 0] = static_cast<float>(p.x());
      dst[3 * k + 1] = static_cast<float>(p.y());
      dst[3 * k + 2] = static_cast<float>(p.z());
    }
  }
}

Vec3 FeatureExtractor::clip_up(const Clip& clip) const { return clip_body(clip).first; }

std::pair<Vec3, PelvisFacing> FeatureExtractor::clip_body(const Clip& clip) const {
  if (rest_stands_ || clip.frames <= 0) return {rest_up_, pelvis_};
  // Up to 64 frames spread over the clip: where, on average, is the neck from the feet?
  std::vector<Vec3> positions(static_cast<std::size_t>(skeleton_->size()));
  std::vector<Quat> rotations(positions.size());
  auto joint = [&](std::span<const Vec3> at, FeatureJoint j) -> const Vec3& {
    return at[static_cast<std::size_t>(map_.joints[static_cast<int>(j)])];
  };
  const int samples = std::min(clip.frames, 64);
  std::vector<Vec3> pelvis(3 * static_cast<std::size_t>(samples));  // root, left hip, right hip
  Vec3 sum = Vec3::Zero();
  for (int i = 0; i < samples; ++i) {
    const int frame = static_cast<int>(static_cast<long long>(i) * clip.frames / samples);
    forward_kinematics(clip, frame, positions, rotations);
    sum += joint(positions, FeatureJoint::neck) -
           0.5 * (joint(positions, FeatureJoint::left_foot) + joint(positions, FeatureJoint::right_foot));
    pelvis[3 * i] = positions[static_cast<std::size_t>(map_.root)];
    pelvis[3 * i + 1] = joint(positions, FeatureJoint::left_hip);
    pelvis[3 * i + 2] = joint(positions, FeatureJoint::right_hip);
  }
  const Vec3 up = snap_to_axis(sum);
  // Its pelvis faces as it does on average in those frames: the hips' left crossed
  // with up, in the pelvis's basis, as pelvis_facing_at_rest measures a rest pose
  // (the root's side of the hips from the majority of frames).
  double above = 0;
  for (int i = 0; i < samples; ++i) {
    above += (pelvis[3 * i] - 0.5 * (pelvis[3 * i + 1] + pelvis[3 * i + 2])).dot(up) < 0.0 ? -1.0 : 1.0;
  }
  PelvisFacing facing;
  facing.up_sign = above < 0.0 ? -1.0 : 1.0;
  Vec3 forward = Vec3::Zero();
  for (int i = 0; i < samples; ++i) {
    const Vec3 left = along_ground(pelvis[3 * i + 1] - pelvis[3 * i + 2], up);
    const auto basis = pelvis_basis(pelvis[3 * i], pelvis[3 * i + 1], pelvis[3 * i + 2], facing.up_sign);
    if (basis && left.norm() > 1e-9) forward += basis->transpose() * left.normalized().cross(up);
  }
  if (forward.norm() > 1e-9) facing.facing = forward.normalized();
  return {up, facing};
}

FeatureMatrix FeatureExtractor::run(const Clip& clip) const {
  FeatureMatrix features(clip.frames, kFeatureDims);
  run(clip, 0, features);
  return features;
}

}  // namespace ps
