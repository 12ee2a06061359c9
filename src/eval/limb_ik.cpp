#include "eval/limb_ik.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "puppet/puppet_model.hpp"

namespace ps {
namespace {

double degrees(double radians) { return radians * 180.0 / std::numbers::pi; }

// The reach clamped to what two bones can span, and the bend between them (radians,
// 0 straight) by the law of cosines.
double clamp_reach(double distance, double upper, double lower) {
  const double total = upper + lower;
  return std::clamp(distance, std::max(std::abs(upper - lower), 0.05 * total) + 1e-9, 0.995 * total);
}
double bend(double reach, double upper, double lower) {
  const double c = (upper * upper + lower * lower - reach * reach) / (2 * upper * lower);
  return std::numbers::pi - std::acos(std::clamp(c, -1.0, 1.0));
}

Vec3 perpendicular(const Vec3& v, const Vec3& to) {
  Vec3 p = v - v.dot(to) * to;
  if (p.norm() < 1e-6) p = Vec3::UnitX() - to.x() * to;
  return p.normalized();
}

}  // namespace

ArmPose reach_arm(const Vec3& target, double upper, double lower, double swivel_deg) {
  const double distance = target.norm();
  const Vec3 d = distance > 1e-9 ? Vec3(target / distance) : Vec3(Vec3::UnitX());
  const double reach = clamp_reach(distance, upper, lower);
  // The angle between the upper arm and the shoulder-hand line.
  const double beta = std::acos(std::clamp((upper * upper + reach * reach - lower * lower) / (2 * upper * reach), -1.0, 1.0));
  const Vec3 natural = perpendicular(Vec3(0.0, -1.0, -0.3).normalized(), d);  // elbow down and a little back
  const double swivel = swivel_deg * std::numbers::pi / 180.0;
  const Vec3 elbow_side = std::cos(swivel) * natural + std::sin(swivel) * d.cross(natural);
  const Vec3 u = std::cos(beta) * d + std::sin(beta) * elbow_side;
  ArmPose out;
  out.abd = degrees(std::atan2(u.y(), u.x()));
  out.flex = degrees(std::asin(std::clamp(u.z(), -1.0, 1.0)));
  // The forearm bends towards the upper arm's local +Z: turn it (twist) towards the hand.
  const Vec3 bend_side = std::sin(beta) * d - std::cos(beta) * elbow_side;
  const Quat untwisted = shoulder_rotation(Side::left, out.abd, out.flex, 0.0);
  out.twist = degrees(std::atan2(-bend_side.dot(untwisted * Vec3::UnitY()), bend_side.dot(untwisted * Vec3::UnitZ())));
  out.elbow = degrees(bend(reach, upper, lower));
  return out;
}

LegPose reach_leg(const Vec3& target, double upper, double lower) {
  const double distance = target.norm();
  const Vec3 e = (distance > 1e-9 ? Vec3(target / distance) : Vec3(-Vec3::UnitY())) * clamp_reach(distance, upper, lower);
  LegPose out;
  const double knee = bend(e.norm(), upper, lower);
  out.knee = degrees(knee);
  // The foot in the hip's frame is (0, wy, wz); Rz(abd) then Rx(-flex) carry it onto e.
  const double wy = -upper - lower * std::cos(knee), wz = -lower * std::sin(knee);
  const double abd = std::asin(std::clamp(-e.x() / wy, -1.0, 1.0));
  out.abd = degrees(abd);
  double flex = std::atan2(wz, wy * std::cos(abd)) - std::atan2(e.z(), e.y());
  flex = std::remainder(flex, 2 * std::numbers::pi);
  out.flex = degrees(flex);
  return out;
}

Vec3 arm_end(const ArmPose& pose, double upper, double lower) {
  const Quat shoulder = shoulder_rotation(Side::left, pose.abd, pose.flex, pose.twist);
  return shoulder * (upper * Vec3::UnitX() + elbow_rotation(Side::left, pose.elbow) * (lower * Vec3::UnitX()));
}

Vec3 leg_end(const LegPose& pose, double upper, double lower) {
  const Quat hip = hip_rotation(Side::left, pose.flex, pose.abd);
  return hip * (Vec3(0, -upper, 0) + knee_rotation(Side::left, pose.knee) * Vec3(0, -lower, 0));
}

}  // namespace ps
