// Retargeting puppet takes onto human skeletons (the paper, section 4.1) and the
// inverse, fitting puppet angles to a human clip.
//
// Mapping: the puppet's T-pose maps to a true T-pose of the human skeleton (arms
// horizontal along the torso frame's ±X, legs straight down), not to the
// skeleton's own rest pose (CMU's arms droop a little and its thighs splay by about
// 20 degrees). So each limb segment of the human takes exactly the direction the
// puppet's segment has in the torso frame, with the human's lengths: the puppet's
// local rotations are conjugated into the human's root frame and followed by the
// minimal rotation that turns the human's rest bone direction onto the puppet's.
// Everything else (spine, clavicles, hip joints, neck, head, hands, feet, fingers)
// keeps its rest pose, so the torso is rigid like the puppet's. A rig whose rest pose
// does not stand (every bone along its local +X: a straight line) is given a pose
// measured from its motion instead (puppet/standing_pose.hpp), which the torso keeps.
//
// The root joint stays at the origin (translation zero: the paper's "the root
// remains at the origin"; the features are root-relative, so its height does not
// matter); its rotation is the torso quaternion, composed with the rotation that
// takes the puppet's torso frame onto the skeleton's rest frame (left, up,
// forward, as FeatureExtractor::rest_forward() defines it).
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "core/error.hpp"
#include "features/body_features.hpp"
#include "features/feature_joints.hpp"
#include "puppet/take_file.hpp"
#include "skeleton/clip.hpp"

namespace ps {

// At most this many frames per retargeted clip, and this many joint rotations in all.
constexpr int kMaxRetargetFrames = 1 << 20;
constexpr long long kMaxRetargetRotations = 1LL << 25;

// The take at fps frames per second from its first sample's time (frame k at
// times_s[0] + k / fps, up to the last sample): torso slerped, angles lerped
// between the neighbouring samples, so irregular and dropped samples are handled.
Expected<std::vector<PuppetPose>> resample_take(const Take& take, double fps);
PuppetPose interpolate_pose(const PuppetPose& a, const PuppetPose& b, double u);

// How Retargeter::fit chooses the puppet's torso and legs.
struct FitOptions {
  // rigid: the rotation that best carries the rest torso (hips, shoulders, neck,
  // head about the root) onto the clip's, heading taken from the root, since the
  // puppet's torso cannot bend like a spine. root: the root (pelvis) rotation.
  enum class Torso { rigid, root } torso = Torso::rigid;
  // The puppet's hip cannot twist, so a bent knee of a turned-in thigh cannot be
  // matched exactly: refine hip flex/abd and knee flex for the least squared
  // error of knee and foot positions, instead of matching the thigh direction.
  bool refine_legs = true;
};

// The limb and torso alignment for one human skeleton; build once, use for many takes.
class Retargeter {
 public:
  // `torso_pose`: local rotations (one per joint) the undriven joints keep, in place
  // of the rest pose (empty: the rest pose).
  static Expected<Retargeter> create(std::shared_ptr<const Skeleton> human,
                                     const JointMapping* mapping = nullptr,
                                     std::span<const Quat> torso_pose = {});
  // For fitting this clip: its rig's rest pose, or its standing pose measured from the
  // clip when the rest pose does not stand (torso_pose_for).
  static Expected<Retargeter> for_clip(const Clip& human, const JointMapping* mapping = nullptr);

  const std::shared_ptr<const Skeleton>& skeleton() const { return skeleton_; }
  const FeatureJointMap& joint_map() const { return map_; }
  // Rotation taking puppet torso-frame vectors into the skeleton's rest (root) frame,
  // or, with a torso pose, into the world of that pose.
  const Quat& torso_to_rest() const { return torso_to_rest_; }

  // Local rotations of every joint for one pose (`local` holds skeleton()->size()).
  void pose(const PuppetPose& pose, std::span<Quat> local) const;
  // A clip of the poses at `fps`, the root at the origin.
  Expected<Clip> clip(std::span<const PuppetPose> poses, double fps) const;

  // Puppet angles whose retargeting onto this skeleton reproduces the clip's limb
  // directions (see take_from_human_clip). The clip must use this skeleton.
  Expected<Take> fit(const Clip& human, const FitOptions& options = {}) const;

 private:
  struct Limb {
    int upper = -1, lower = -1;  // joints whose rotations swing the two segments
    int end = -1;                // the hand or foot
    Quat align_upper = Quat::Identity(), align_lower = Quat::Identity();  // rest -> puppet direction
    // World rotations in the torso pose of the upper joint, its parent, the lower
    // joint and its parent (all the identity for the rest pose).
    Quat frame_upper = Quat::Identity(), parent_upper = Quat::Identity();
    Quat frame_lower = Quat::Identity(), parent_lower = Quat::Identity();
  };
  std::shared_ptr<const Skeleton> skeleton_;
  FeatureJointMap map_;
  Quat torso_to_rest_ = Quat::Identity();
  PelvisFacing pelvis_;  // FeatureExtractor::pelvis_facing()
  std::vector<Quat> torso_pose_;    // local rotations of undriven joints; empty: identity
  std::vector<Vec3> pose_points_;   // joint positions in the torso (or rest) pose
  Quat map_root_frame_ = Quat::Identity();  // the feature root's world rotation in it
  Limb arms_[2], legs_[2];  // [left, right]
};

Expected<Clip> retarget(const Take& take, std::shared_ptr<const Skeleton> human, double fps,
                        const JointMapping* mapping = nullptr);

// The take on the puppet's own skeleton (puppet_skeleton()), for display.
Expected<Clip> puppet_clip(const Take& take, double fps);

// The inverse of retarget, a simulated puppeteer's starting point: per frame of the
// human clip (times frame / fps), the torso quaternion is the rigid fit of the
// human's torso or its root's world rotation (see FitOptions), shoulder abd/flex come from the upper arm's
// direction in the torso frame, twist from the plane of the forearm, elbow flex from
// the angle between upper and lower arm, hip flex/abd from the thigh direction and
// knee flex from the shank projected on the plane the knee can bend in (the puppet's
// hip has no twist; refined, see FitOptions). Angles are unwrapped from frame to
// frame. A clip with fewer than 2 frames is an error.
Expected<Take> take_from_human_clip(const Clip& human, const JointMapping* mapping = nullptr,
                                    const FitOptions& options = {});

}  // namespace ps
