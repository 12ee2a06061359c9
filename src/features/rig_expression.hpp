// The same motion expressed on another rig: other joint frames (so another rest pose
// and other bone-local axes), another up axis or another length unit, every joint's
// world position kept (turned with the world for another up axis). For making the
// re-expressed copies the rest-pose invariance is measured on (`convert --rest --up
// --unit`, tests/puppet/rest_pose_test.cpp, scripts/reexpressed-copies.sh).
#pragma once

#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "features/feature_joints.hpp"
#include "skeleton/clip.hpp"

namespace ps {

// The clip with each joint's frame turned by change[j] (world W'_j = W_j C_j):
// offsets o'_j = C_parent^-1 o_j, rotations q'_j = C_parent^-1 q_j C_j, translations
// C_parent^-1 t_j. World positions are unchanged; the rest pose (every rotation the
// identity) is another. End sites keep the identity rotation.
Clip with_joint_frames(const Clip& clip, std::span<const Quat> change);
// The whole world turned by `world` (offsets, rotations and translations).
Clip turned_world(const Clip& clip, const Quat& world);
// Every length times `factor`.
Clip scaled_lengths(const Clip& clip, double factor);

// Frame changes giving an A-pose at rest: each upper arm and forearm turned 45 degrees
// down (towards the rest pose's feet) from its rest direction. The rest pose must
// stand (FeatureExtractor::rest_stands), or the arms have no down.
Expected<std::vector<Quat>> a_pose_frames(const Skeleton& skeleton, const JointMapping* mapping = nullptr);
// Frame changes putting every bone along its joint's local +X (a joint's first child
// with a length gives its bone), twisted about it by twist_step_deg times the joint's
// number: at rest the skeleton lies along one line.
std::vector<Quat> along_x_frames(const Skeleton& skeleton, double twist_step_deg = 0.0);

enum class RestChoice { as_is, a_pose, along_x };
enum class UpChoice { y, z };
std::optional<RestChoice> parse_rest_choice(std::string_view text);  // as-is, a-pose, along-x
std::optional<UpChoice> parse_up_choice(std::string_view text);      // y, z
// Metres per unit of a length unit's name: m, cm, mm, inch.
std::optional<double> parse_length_unit(std::string_view text);

// The clip with the rest pose chosen (its own, an A-pose, every bone along +X), then
// stood along +Z when `up` is z (a turn of +90 degrees about +X).
Expected<Clip> re_express(const Clip& clip, RestChoice rest, UpChoice up, const JointMapping* mapping = nullptr);

}  // namespace ps
