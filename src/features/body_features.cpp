#include "features/body_features.hpp"

#include <algorithm>
#include <cmath>

namespace ps {

Mat3 body_frame_from_root(const Quat& root_world_rotation, const Vec3& rest_forward,
                          const Vec3& rest_left) {
  Vec3 forward = root_world_rotation * rest_forward;
  forward.y() = 0.0;
  double length = forward.norm();
  if (length < 0.2) {
    // The root's forward points nearly straight up or down (a handstand, lying on
    // the back): take the heading from its left axis instead, left x up = forward.
    Vec3 left = root_world_rotation * rest_left;
    left.y() = 0.0;
    forward = left.cross(Vec3::UnitY());
    length = forward.norm();
    if (length < 1e-9) forward = Vec3::UnitZ(), length = 1.0;
  }
  const Vec3 z = forward / length;
  const Vec3 y = Vec3::UnitY();
  const Vec3 x = y.cross(z);
  Mat3 body_R_world;
  body_R_world.row(0) = x.transpose();
  body_R_world.row(1) = y.transpose();
  body_R_world.row(2) = z.transpose();
  return body_R_world;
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
  const auto rest = s.rest_positions_m();
  const Vec3 hips = rest[map->joints[static_cast<int>(FeatureJoint::left_hip)]] -
                    rest[map->joints[static_cast<int>(FeatureJoint::right_hip)]];
  Vec3 left = hips - hips.dot(Vec3::UnitY()) * Vec3::UnitY();
  if (left.norm() > 1e-9) {
    extractor.rest_left_ = left.normalized();
    extractor.rest_forward_ = extractor.rest_left_.cross(Vec3::UnitY());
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
    const Mat3 body_R_world = body_frame_from_root(rot[root_slot], rest_forward_, rest_left_);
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

FeatureMatrix FeatureExtractor::run(const Clip& clip) const {
  FeatureMatrix features(clip.frames, kFeatureDims);
  run(clip, 0, features);
  return features;
}

}  // namespace ps
