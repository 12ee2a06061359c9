// A clip: a skeleton and, per frame, the local rotation of every joint and the local
// translation of the joints that have position channels (the root, at least).
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "math/rotation.hpp"
#include "skeleton/skeleton.hpp"

namespace ps {

struct Clip {
  std::shared_ptr<const Skeleton> skeleton;
  double fps = 120.0;
  int frames = 0;
  // Joints whose local position comes from the clip rather than the skeleton's
  // offset, in ascending order. The root is always first.
  std::vector<int> translated_joints;
  // frames x skeleton->size(), row-major by frame: rotation of each joint relative to
  // its parent's frame. End sites carry the identity.
  std::vector<Quat> rotations;
  // frames x translated_joints.size(): local positions in metres, parent frame.
  std::vector<Vec3> translations;

  // Where it came from, for messages and listings.
  std::string source;  // file path
  std::string format;  // "bvh", "asf/amc"
  std::string take_name;  // the animation's own name (FBX, glTF, Collada), if it has one

  int joint_count() const { return skeleton ? skeleton->size() : 0; }
  double duration_s() const { return fps > 0 ? frames / fps : 0.0; }
  std::span<const Quat> frame_rotations(int frame) const {
    return {rotations.data() + static_cast<std::size_t>(frame) * joint_count(),
            static_cast<std::size_t>(joint_count())};
  }
  std::span<const Vec3> frame_translations(int frame) const {
    return {translations.data() + static_cast<std::size_t>(frame) * translated_joints.size(),
            translated_joints.size()};
  }

  // Checks the shapes above agree; readers call it before handing a clip out.
  Status validate() const;
};

// Frames [start, end) of a clip as a new clip.
Expected<Clip> slice(const Clip& clip, int start, int end);

}  // namespace ps
