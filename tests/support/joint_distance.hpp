// Comparing two clips of the same motion joint by joint, for the format round trips.
#pragma once

#include <algorithm>
#include <cmath>

#include "skeleton/kinematics.hpp"

namespace ps::test {

// The largest distance between the two clips' joints (matched by name) over the frames
// both have, in metres; infinity when a joint of `a` is missing from `b`.
inline double max_joint_distance_m(const Clip& a, const Clip& b) {
  const ClipPoses pa = forward_kinematics(a);
  const ClipPoses pb = forward_kinematics(b);
  double worst = 0;
  for (int j = 0; j < a.joint_count(); ++j) {
    const auto k = b.skeleton->find(a.skeleton->joint_name(j));
    if (!k) return INFINITY;
    for (int f = 0; f < std::min(a.frames, b.frames); ++f) {
      worst = std::max(worst, (pa.position(f, j) - pb.position(f, *k)).norm());
    }
  }
  return worst;
}

}  // namespace ps::test
