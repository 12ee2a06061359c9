// Features from joint world positions alone: a rig known only by its joints' names,
// parents and per-frame positions (what Blender's evaluated bones or a notebook give),
// with no rotations or rest pose. The joints are found by the same automatic mapping
// as for motion files (feature_joints.hpp), on a skeleton whose rest pose is the
// first frame, and each frame's body-centred frame comes from its positions
// (body_frame_from_positions), so the features equal FeatureExtractor's for the same
// motion.
#pragma once

#include <string>
#include <vector>

#include "core/error.hpp"
#include "features/body_features.hpp"
#include "features/feature_joints.hpp"
#include "skeleton/skeleton.hpp"

namespace ps {

struct JointPositions {
  std::vector<std::string> names;
  std::vector<int> parents;      // index into names, -1 for a root
  std::vector<char> end_sites;   // per joint, a tip without a rotation (a BVH End Site); empty: none
  int frames = 0;
  double fps = 30.0;
  std::vector<Vec3> positions_m; // frames x joints, row-major by frame, world metres
  // The rig's rest pose (joints, world metres; empty: unknown), for which way its
  // pelvis faces: without it the pelvis faces its own way (left x up), which differs
  // from the rest forward of a rig whose pelvis leans at rest (CMU's ASF).
  std::vector<Vec3> rest_m;
  std::string source;            // for messages

  int joints() const { return static_cast<int>(names.size()); }
  const Vec3& at(int frame, int joint) const {
    return positions_m[static_cast<std::size_t>(frame) * names.size() + static_cast<std::size_t>(joint)];
  }
};

// Usage error naming the first problem: sizes that disagree, a parent out of range,
// no frame, a rate that is not positive, a position that is not finite.
Status validate_positions(const JointPositions& rig);

// The rig as a Skeleton whose rest pose is frame 0 (a joint's offset: its position less
// its parent's). A rig with several roots (Blender armatures often have control bones
// beside the body) gets one root above them, named "<origin>", at the world origin.
// built_of_input[j] receives the skeleton joint of input joint j.
Expected<Skeleton> skeleton_from_positions(const JointPositions& rig, std::vector<int>& built_of_input);

// Positions at `fps`, sampled at resample()'s times (features/resample.hpp), linearly.
Expected<JointPositions> resample_positions(const JointPositions& rig, double fps);

// frames x 42 features of every frame; `up` is the world's up (unit axis). A rig that
// is not a humanoid is map_feature_joints' unsupported error. `mapping` may be null.
Expected<FeatureMatrix> positions_features(const JointPositions& rig, const Vec3& up,
                                           const JointMapping* mapping = nullptr);

}  // namespace ps
