// Resampling takes and driving a human skeleton's limbs with puppet angles.
#include "puppet/retarget.hpp"

#include <cmath>

#include "features/body_features.hpp"
#include "puppet/standing_pose.hpp"

namespace ps {

namespace {

bool is_ancestor(const Skeleton& s, int ancestor, int joint) {
  for (int j = s.parent(joint); j >= 0; j = s.parent(j)) {
    if (j == ancestor) return true;
  }
  return false;
}

Status check_fps(double fps) {
  if (!std::isfinite(fps) || fps <= 0.0 || fps > 10000.0) {
    return make_error(ErrorKind::usage, "frame rate must be in (0, 10000] fps, got {}", fps);
  }
  return ok();
}

}  // namespace

PuppetPose interpolate_pose(const PuppetPose& a, const PuppetPose& b, double u) {
  PuppetPose out;
  out.torso = a.torso.slerp(u, b.torso).normalized();  // Eigen takes the shorter arc
  for (int k = 0; k < kPuppetAngleCount; ++k) {
    puppet_angle(out, k) = (1.0 - u) * puppet_angle(a, k) + u * puppet_angle(b, k);
  }
  return out;
}

Expected<std::vector<PuppetPose>> resample_take(const Take& take, double fps) {
  if (auto status = check_fps(fps); !status) return status.take_error();
  if (auto status = validate_take(take); !status) {
    Error error = status.take_error();
    error.file = take.source;
    return error;
  }
  const double t0 = take.times_s.front();
  const double span = take.times_s.back() - t0;
  // The small slack keeps a take sampled exactly at fps from losing its last frame.
  const double count = std::floor(span * fps * (1.0 + 1e-12) + 1e-9) + 1.0;
  if (!(count <= kMaxRetargetFrames)) {
    return file_error(ErrorKind::bad_input, take.source, "take lasts {} s: {} frames at {} fps is more than the {} allowed", span,
                             count, fps, kMaxRetargetFrames);
  }
  const int frames = static_cast<int>(count);
  std::vector<PuppetPose> poses;
  poses.reserve(frames);
  std::size_t i = 0;  // the segment [times[i], times[i + 1]] holding the current time
  const std::size_t last = take.times_s.size() - 1;
  for (int f = 0; f < frames; ++f) {
    const double t = t0 + f / fps;
    while (i + 1 < last && take.times_s[i + 1] <= t) ++i;
    const double a = take.times_s[i], b = take.times_s[i + 1];
    const double u = std::clamp((t - a) / (b - a), 0.0, 1.0);
    poses.push_back(interpolate_pose(take.poses[i], take.poses[i + 1], u));
  }
  return poses;
}

Expected<Retargeter> Retargeter::create(std::shared_ptr<const Skeleton> human,
                                        const JointMapping* mapping, std::span<const Quat> torso_pose) {
  if (!human || human->size() == 0) return make_error(ErrorKind::usage, "retarget: no skeleton");
  if (!torso_pose.empty() && torso_pose.size() != static_cast<std::size_t>(human->size())) {
    return make_error(ErrorKind::usage, "retarget: a torso pose of {} rotations for a skeleton of {} joints",
                      torso_pose.size(), human->size());
  }
  auto extractor = FeatureExtractor::create(human, mapping);
  if (!extractor) return extractor.take_error();
  const Skeleton& s = *human;
  Retargeter r;
  r.skeleton_ = human;
  r.map_ = extractor->joint_map();
  r.pelvis_ = extractor->pelvis_facing();
  auto joint = [&](FeatureJoint f) { return r.map_.joints[static_cast<int>(f)]; };
  // World rotations of every joint in the pose the torso keeps (the rest pose: all
  // the identity, and the rest positions).
  std::vector<Quat> frames(s.size(), Quat::Identity());
  if (torso_pose.empty()) {
    r.pose_points_ = s.rest_positions_m();
    // The rig's own up (+Z for a Z-up rig) and facing direction at rest.
    const Vec3 forward = extractor->rest_forward();
    const Vec3 up = extractor->rest_up();
    Mat3 torso;  // columns: the puppet's +X (left), +Y (up), +Z (forward) in the rest frame
    torso.col(0) = up.cross(forward);
    torso.col(1) = up;
    torso.col(2) = forward;
    r.torso_to_rest_ = Quat(torso).normalized();
  } else {
    r.torso_pose_.assign(torso_pose.begin(), torso_pose.end());
    r.pose_points_.resize(s.size());
    for (int j = 0; j < s.size(); ++j) {
      const int p = s.parent(j);
      const Quat q = torso_pose[j].normalized();
      frames[j] = p < 0 ? q : (frames[p] * q).normalized();
      r.pose_points_[j] = p < 0 ? s.offset_m(j) : r.pose_points_[p] + frames[p] * s.offset_m(j);
    }
    // The puppet's torso frame is the pose's body-centred frame, measured as the
    // features measure it: up the axis its neck stands above its feet along.
    const auto& at = r.pose_points_;
    const Vec3 feet = 0.5 * (at[joint(FeatureJoint::left_foot)] + at[joint(FeatureJoint::right_foot)]);
    const Vec3 up = snap_to_axis(at[joint(FeatureJoint::neck)] - feet);
    const BodyPoints points{at[r.map_.root], at[joint(FeatureJoint::left_hip)], at[joint(FeatureJoint::right_hip)],
                            at[joint(FeatureJoint::left_shoulder)], at[joint(FeatureJoint::right_shoulder)]};
    const Vec3 hips = along_ground(points.left_hip - points.right_hip, up);
    // Its pelvis faces as it does in that pose, which stands (FeatureExtractor::clip_body
    // measures a clip's pelvis in the same way).
    r.pelvis_ = pelvis_facing_at_rest(points.root, points.left_hip, points.right_hip, up);
    const Mat3 body_R_world = body_frame_from_positions(points, r.pelvis_, up, hips);
    r.torso_to_rest_ = Quat(Mat3(body_R_world.transpose())).normalized();
    r.map_root_frame_ = frames[r.map_.root];
  }

  const auto& rest = r.pose_points_;
  struct Chain {
    FeatureJoint a, b, c;
    Vec3 puppet_direction;
    Limb* limb;
  };
  const Chain chains[] = {
      {FeatureJoint::left_shoulder, FeatureJoint::left_elbow, FeatureJoint::left_hand,
       rest_arm_direction(Side::left), &r.arms_[0]},
      {FeatureJoint::right_shoulder, FeatureJoint::right_elbow, FeatureJoint::right_hand,
       rest_arm_direction(Side::right), &r.arms_[1]},
      {FeatureJoint::left_hip, FeatureJoint::left_knee, FeatureJoint::left_foot,
       rest_leg_direction(), &r.legs_[0]},
      {FeatureJoint::right_hip, FeatureJoint::right_knee, FeatureJoint::right_foot,
       rest_leg_direction(), &r.legs_[1]},
  };
  std::vector<char> used(s.size(), 0);
  used[0] = 1;
  for (const Chain& chain : chains) {
    const int a = joint(chain.a), b = joint(chain.b), c = joint(chain.c);
    if (!is_ancestor(s, a, b) || !is_ancestor(s, b, c) || used[a] || used[b]) {
      return make_error(ErrorKind::unsupported,
                        "skeleton '{}': {} ('{}'), {} ('{}') and {} ('{}') are not one chain of "
                        "distinct joints below the root, so the puppet's limb cannot drive them",
                        s.name(), feature_joint_name(chain.a), s.joint_name(a),
                        feature_joint_name(chain.b), s.joint_name(b), feature_joint_name(chain.c),
                        s.joint_name(c));
    }
    used[a] = used[b] = 1;
    const Vec3 upper = rest[b] - rest[a], lower = rest[c] - rest[b];
    if (upper.norm() < 1e-6 || lower.norm() < 1e-6) {
      return make_error(ErrorKind::unsupported, "skeleton '{}': the segment after '{}' or '{}' has no length",
                        s.name(), s.joint_name(a), s.joint_name(b));
    }
    const Vec3 target = r.torso_to_rest_ * chain.puppet_direction;
    chain.limb->upper = a;
    chain.limb->lower = b;
    chain.limb->end = c;
    chain.limb->align_upper = Quat::FromTwoVectors(upper, target);
    chain.limb->align_lower = Quat::FromTwoVectors(lower, target);
    chain.limb->frame_upper = frames[a];
    chain.limb->parent_upper = frames[s.parent(a)];
    chain.limb->frame_lower = frames[b];
    chain.limb->parent_lower = frames[s.parent(b)];
  }
  return r;
}

Expected<Retargeter> Retargeter::for_clip(const Clip& human, const JointMapping* mapping) {
  auto torso_pose = torso_pose_for(human, mapping);
  if (!torso_pose) return torso_pose.take_error();
  return create(human.skeleton, mapping, *torso_pose);
}

void Retargeter::pose(const PuppetPose& pose, std::span<Quat> local) const {
  if (torso_pose_.empty()) {
    std::fill(local.begin(), local.end(), Quat::Identity());
  } else {
    std::copy(torso_pose_.begin(), torso_pose_.end(), local.begin());
  }
  const Quat& t = torso_to_rest_;
  // The puppet's world (+Y up, +Z ahead) carried into the rig's (t): a Z-up rig's
  // take stands along +Z like its clips. With a torso pose, the whole pose turns.
  const Quat turn = (t * pose.torso.normalized() * t.conjugate()).normalized();
  local[0] = torso_pose_.empty() ? turn : (turn * local[0]).normalized();
  const PuppetLimbRotations p = limb_rotations(pose);
  // Puppet rotation R (torso frame) in the rig's world: t R t^-1. The segments turn
  // from their directions in the torso (or rest) pose, whose joint frames (the
  // identity at rest) are kept about them; the joints between keep that pose.
  auto drive = [&](const Limb& limb, const Quat& upper, const Quat& lower) {
    local[limb.upper] =
        (limb.parent_upper.conjugate() * t * upper * t.conjugate() * limb.align_upper * limb.frame_upper).normalized();
    local[limb.lower] = (limb.parent_lower.conjugate() * limb.align_upper.conjugate() * t * lower *
                         t.conjugate() * limb.align_lower * limb.frame_lower)
                            .normalized();
  };
  drive(arms_[0], p.l_shoulder, p.l_elbow);
  drive(arms_[1], p.r_shoulder, p.r_elbow);
  drive(legs_[0], p.l_hip, p.l_knee);
  drive(legs_[1], p.r_hip, p.r_knee);
}

Expected<Clip> Retargeter::clip(std::span<const PuppetPose> poses, double fps) const {
  if (auto status = check_fps(fps); !status) return status.take_error();
  const int joints = skeleton_->size();
  if (poses.empty() || poses.size() > static_cast<std::size_t>(kMaxRetargetFrames) ||
      static_cast<long long>(poses.size()) * joints > kMaxRetargetRotations) {
    return make_error(ErrorKind::usage, "retarget: {} frames of {} joints is out of range", poses.size(),
                      joints);
  }
  Clip clip;
  clip.skeleton = skeleton_;
  clip.fps = fps;
  clip.frames = static_cast<int>(poses.size());
  clip.translated_joints = {0};
  clip.translations.assign(poses.size(), Vec3::Zero());  // the root stays at the origin
  clip.rotations.resize(poses.size() * static_cast<std::size_t>(joints));
  clip.format = "puppet take";
  for (std::size_t f = 0; f < poses.size(); ++f) {
    pose(poses[f], std::span<Quat>(clip.rotations.data() + f * joints, static_cast<std::size_t>(joints)));
  }
  if (auto status = clip.validate(); !status) return status.take_error();
  return clip;
}

Expected<Clip> retarget(const Take& take, std::shared_ptr<const Skeleton> human, double fps,
                        const JointMapping* mapping) {
  auto poses = resample_take(take, fps);
  if (!poses) return poses.take_error();
  auto retargeter = Retargeter::create(std::move(human), mapping);
  if (!retargeter) return retargeter.take_error();
  auto clip = retargeter->clip(*poses, fps);
  if (clip) clip->source = take.source;
  return clip;
}

Expected<Clip> puppet_clip(const Take& take, double fps) {
  return retarget(take, puppet_skeleton(), fps);
}

Expected<Take> take_from_human_clip(const Clip& human, const JointMapping* mapping,
                                    const FitOptions& options) {
  auto retargeter = Retargeter::for_clip(human, mapping);
  if (!retargeter) return retargeter.take_error();
  return retargeter->fit(human, options);
}

}  // namespace ps
