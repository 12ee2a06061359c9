// Retargeter::fit: puppet angles from a human clip (the inverse of Retargeter::pose,
// see retarget.hpp): a rigid-torso fit, analytic arm angles, least-squares legs.
#include <cmath>

#include <Eigen/SVD>

#include "features/body_features.hpp"
#include "puppet/retarget.hpp"
#include "skeleton/kinematics.hpp"

namespace ps {

namespace {

const Mat3 kMirror = Eigen::Vector3d(-1, 1, 1).asDiagonal();

// Below this sine of the elbow angle the forearm's plane is noise: keep the previous
// frame's twist instead.
constexpr double kStraightSine = 0.05;

struct ArmAngles {
  double abd = 0, flex = 0, twist = 0, elbow = 0;
};

// Left-arm angles for upper-arm direction u and forearm direction v (torso frame).
// z_ref: the upper arm's local +Z of the previous frame (the elbow's bending
// direction), updated; zero on the first frame.
ArmAngles solve_arm(const Vec3& u, const Vec3& v, Vec3& z_ref) {
  const Vec3 x = u.normalized();
  const Vec3 w = v.normalized();
  Vec3 n = w - w.dot(x) * x;
  Vec3 z;
  if (n.norm() > kStraightSine) {
    z = n.normalized();
  } else {
    Vec3 ref = z_ref - z_ref.dot(x) * x;
    if (ref.norm() < 0.1) {
      // No usable previous frame: the bending direction of twist 0.
      const double flex = std::asin(std::clamp(x.z(), -1.0, 1.0));
      const double abd = std::atan2(x.y(), x.x());
      ref = axis_rotation(Axis::z, abd) * (axis_rotation(Axis::y, -flex) * Vec3::UnitZ());
      ref -= ref.dot(x) * x;
    }
    z = ref.normalized();
  }
  z_ref = z;
  Mat3 frame;
  frame.col(0) = x;
  frame.col(1) = z.cross(x);
  frame.col(2) = z;
  const Quat r(frame);
  const auto e = quat_to_euler(r, {Axis::z, Axis::y, Axis::x});
  ArmAngles out;
  out.abd = rad_to_deg(e[0]);
  out.flex = rad_to_deg(-e[1]);
  out.twist = rad_to_deg(e[2]);
  // The forearm in the upper arm's frame lies in its local XZ plane.
  const Vec3 local = shoulder_rotation(Side::left, out.abd, out.flex, out.twist).conjugate() * w;
  out.elbow = rad_to_deg(std::atan2(local.z(), local.x()));
  return out;
}

struct LegAngles {
  double flex = 0, abd = 0, knee = 0;
};

// Left-leg angles for thigh direction u and shank direction v (torso frame).
LegAngles solve_leg(const Vec3& u, const Vec3& v) {
  const Vec3 x = u.normalized();
  LegAngles out;
  out.abd = rad_to_deg(std::asin(std::clamp(x.x(), -1.0, 1.0)));
  out.flex = rad_to_deg(std::atan2(x.z(), -x.y()));
  // The knee bends about the thigh's local X only: project the shank on that plane.
  const Vec3 local = hip_rotation(Side::left, out.flex, out.abd).conjugate() * v.normalized();
  out.knee = rad_to_deg(std::atan2(-local.z(), -local.y()));
  return out;
}

// Knee and foot relative to the hip (torso frame, left leg) for angles in degrees.
void leg_points(const Vec3& angles, double thigh, double shank, Vec3& knee, Vec3& foot) {
  const Quat hip = hip_rotation(Side::left, angles[0], angles[1]);
  knee = hip * Vec3(0, -thigh, 0);
  foot = knee + hip * (knee_rotation(Side::left, angles[2]) * Vec3(0, -shank, 0));
}

// Damped Gauss-Newton on (flex, abd, knee) for the least squared knee and foot
// error, from the analytic solution; a step is kept only if it lowers the error.
LegAngles refine_leg(const LegAngles& start, const Vec3& u, const Vec3& v) {
  const double thigh = u.norm(), shank = v.norm();
  const Vec3 knee_target = u, foot_target = u + v;
  auto residual = [&](const Vec3& a) {
    Vec3 knee, foot;
    leg_points(a, thigh, shank, knee, foot);
    Eigen::Matrix<double, 6, 1> r;
    r << knee - knee_target, foot - foot_target;
    return r;
  };
  Vec3 a(start.flex, start.abd, start.knee);
  Eigen::Matrix<double, 6, 1> r = residual(a);
  double cost = r.squaredNorm();
  double damping = 1e-3;
  for (int iteration = 0; iteration < 12 && cost > 1e-12; ++iteration) {
    Eigen::Matrix<double, 6, 3> jacobian;
    for (int k = 0; k < 3; ++k) {
      Vec3 step = a;
      step[k] += 1e-4;
      jacobian.col(k) = (residual(step) - r) / 1e-4;
    }
    Mat3 normal = jacobian.transpose() * jacobian;
    normal.diagonal() *= 1.0 + damping;
    normal.diagonal().array() += 1e-12;
    const Vec3 next = a - normal.ldlt().solve(jacobian.transpose() * r);
    const Eigen::Matrix<double, 6, 1> r_next = residual(next);
    if (r_next.squaredNorm() < cost) {
      a = next, r = r_next, cost = r.squaredNorm();
      damping *= 0.3;
    } else {
      damping *= 10.0;
    }
  }
  return LegAngles{a[0], a[1], a[2]};
}

}  // namespace

Expected<Take> Retargeter::fit(const Clip& human, const FitOptions& options) const {
  if (!human.skeleton || human.skeleton->size() != skeleton_->size()) {
    return make_error(ErrorKind::usage, "fit: the clip does not use the retargeter's skeleton");
  }
  if (auto status = human.validate(); !status) return status.take_error();
  if (human.frames < 2 || !std::isfinite(human.fps) || human.fps <= 0.0) {
    return file_error(ErrorKind::bad_input, human.source, "a take needs at least 2 frames at a positive frame rate ({} frames at {} fps)",
                             human.frames, human.fps);
  }
  const int joints = skeleton_->size();
  std::vector<Vec3> positions(joints);
  std::vector<Quat> rotations(joints);
  Take take;
  take.source = human.source;
  take.times_s.reserve(human.frames);
  take.poses.reserve(human.frames);
  Vec3 z_ref[2] = {Vec3::Zero(), Vec3::Zero()};
  // The rigid torso: rest points about the root, each weighted by the number of
  // feature joints it carries (a torso error at a shoulder or hip moves its whole
  // limb), which minimises the summed squared feature error of a rigid torso.
  const auto& rest = pose_points_;  // the rest pose's, or the torso pose's
  const Vec3 rest_left = torso_to_rest_ * Vec3::UnitX();
  const Vec3 world_up = torso_to_rest_ * Vec3::UnitY();  // the rig's up (pose() keeps it)
  using FJ = FeatureJoint;
  const std::pair<FJ, double> torso_points[] = {
      {FJ::left_shoulder, 3.0}, {FJ::right_shoulder, 3.0}, {FJ::left_hip, 3.0},
      {FJ::right_hip, 3.0},     {FJ::neck, 1.0},           {FJ::head, 1.0}};
  // The body-centred frame as FeatureExtractor measures it, so that the take's
  // heading is the features' and its retargeting lands where the clip's features are.
  auto at = [&](std::span<const Vec3> points, FJ joint) -> const Vec3& {
    return points[map_.joints[static_cast<int>(joint)]];
  };
  auto body_frame = [&](std::span<const Vec3> p, const Vec3& root, const Vec3& up,
                        const Vec3& previous_left) {
    const BodyPoints points{root, at(p, FJ::left_hip), at(p, FJ::right_hip),
                            at(p, FJ::left_shoulder), at(p, FJ::right_shoulder)};
    return body_frame_from_positions(points, pelvis_, up, previous_left);
  };
  std::vector<Vec3> turned(joints);  // the rest torso under a fitted rotation
  Vec3 previous_left = rest_left;
  for (int f = 0; f < human.frames; ++f) {
    forward_kinematics(human, f, positions, rotations);
    PuppetPose pose;
    // The turn of the whole torso (or rest) pose: the root's world rotation less its
    // rotation in that pose.
    Quat root_world = rotations[map_.root] * map_root_frame_.conjugate();
    if (options.torso == FitOptions::Torso::rigid) {
      const Mat3 body_R_world = body_frame(positions, positions[map_.root], world_up, previous_left);
      previous_left = body_R_world.row(0).transpose();
      Mat3 m = Mat3::Zero();
      for (const auto& [joint, weight] : torso_points) {
        const int j = map_.joints[static_cast<int>(joint)];
        m += weight * (body_R_world * (positions[j] - positions[map_.root])) *
             (rest[j] - rest[map_.root]).transpose();
      }
      const Eigen::JacobiSVD<Mat3> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Mat3 fix = Mat3::Identity();
      fix(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
      const Mat3 fitted = svd.matrixU() * fix * svd.matrixV().transpose();
      // Its heading would turn the body-centred frame: take it out, measured as the
      // features measure it on the rest torso so turned (in the body frame: +Y up).
      for (const auto& [joint, weight] : torso_points) {
        const int j = map_.joints[static_cast<int>(joint)];
        turned[j] = fitted * (rest[j] - rest[map_.root]);
      }
      const Mat3 level = body_frame(turned, Vec3::Zero(), Vec3::UnitY(), Vec3::UnitX()) * fitted;
      root_world = Quat(body_R_world.transpose() * level);
    }
    // The inverse of pose(): root = t torso t^-1.
    pose.torso = (torso_to_rest_.conjugate() * root_world * torso_to_rest_).normalized();
    if (f > 0 && pose.torso.dot(take.poses.back().torso) < 0.0) pose.torso.coeffs() *= -1.0;
    // World vectors into the torso frame: first out of the rig's world (t^-1).
    const Quat to_torso = pose.torso.conjugate() * torso_to_rest_.conjugate();
    // Segment directions in the torso frame, mirrored for the right side.
    auto segment = [&](const Limb& limb, bool right, Vec3& upper, Vec3& lower) {
      upper = to_torso * (positions[limb.lower] - positions[limb.upper]);
      lower = to_torso * (positions[limb.end] - positions[limb.lower]);
      if (right) upper = kMirror * upper, lower = kMirror * lower;
    };
    Vec3 u, v;
    segment(arms_[0], false, u, v);
    const ArmAngles la = solve_arm(u, v, z_ref[0]);
    segment(arms_[1], true, u, v);
    const ArmAngles ra = solve_arm(u, v, z_ref[1]);
    segment(legs_[0], false, u, v);
    LegAngles ll = solve_leg(u, v);
    if (options.refine_legs) ll = refine_leg(ll, u, v);
    segment(legs_[1], true, u, v);
    LegAngles rl = solve_leg(u, v);
    if (options.refine_legs) rl = refine_leg(rl, u, v);
    pose.l_shoulder_abd = la.abd, pose.l_shoulder_flex = la.flex, pose.l_shoulder_twist = la.twist;
    pose.l_elbow_flex = la.elbow;
    pose.r_shoulder_abd = ra.abd, pose.r_shoulder_flex = ra.flex, pose.r_shoulder_twist = ra.twist;
    pose.r_elbow_flex = ra.elbow;
    pose.l_hip_flex = ll.flex, pose.l_hip_abd = ll.abd, pose.l_knee_flex = ll.knee;
    pose.r_hip_flex = rl.flex, pose.r_hip_abd = rl.abd, pose.r_knee_flex = rl.knee;
    if (f > 0) {
      // Unwrap: the same angle modulo 360 degrees nearest the previous frame's.
      const PuppetPose& previous = take.poses.back();
      for (int k = 0; k < kPuppetAngleCount; ++k) {
        double& angle = puppet_angle(pose, k);
        angle += 360.0 * std::round((puppet_angle(previous, k) - angle) / 360.0);
      }
    }
    take.times_s.push_back(f / human.fps);
    take.poses.push_back(pose);
  }
  return take;
}

}  // namespace ps
