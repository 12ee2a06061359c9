// A pose of the rig measured from its motion, for rigs whose rest pose does not
// stand (a game rig with every bone along its local +X lies in one straight line at
// rest): retargeting keeps the torso (spine, clavicles, hip joints, neck, head) as it
// is in this pose instead of in the rest pose, and the fit of a clip measures the
// torso against it.
#pragma once

#include <span>
#include <vector>

#include "core/error.hpp"
#include "features/feature_joints.hpp"
#include "skeleton/clip.hpp"

namespace ps {

// The local rotations (one per joint) of the clip's most typical frame: of up to 256
// frames spread over the clip, the one whose torso joints (hips, shoulders, neck,
// head in the body-centred frame) lie nearest their median. Measured from joint
// positions only, so the same motion on another rig picks the same frame. Empty for
// a clip without frames.
Expected<std::vector<Quat>> standing_pose(const Clip& clip, const JointMapping* mapping = nullptr);

// standing_pose(clip) when the clip's rest pose does not stand (FeatureExtractor::
// rest_stands), else empty: a rig whose rest pose stands keeps it.
Expected<std::vector<Quat>> torso_pose_for(const Clip& clip, const JointMapping* mapping = nullptr);

}  // namespace ps
