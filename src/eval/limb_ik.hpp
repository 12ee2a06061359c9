// Two-bone inverse kinematics on the puppet's limbs (puppet_model.hpp), for the
// effector puppeteer: angles that put the hand or foot at a target relative to the
// shoulder or hip, in the torso frame, for the left side (mirror the target's x for
// the right). The arm has one free choice, the elbow's swivel about the
// shoulder-hand line; the leg has none (the puppet's hip cannot twist).
#pragma once

#include "math/rotation.hpp"

namespace ps {

struct ArmPose {
  double abd = 0, flex = 0, twist = 0, elbow = 0;  // degrees
};
struct LegPose {
  double flex = 0, abd = 0, knee = 0;  // degrees
};

// Reaches shorter than |upper - lower| or longer than upper + lower are clamped.
// swivel_deg turns the elbow about the shoulder-hand line from elbow-down-and-back.
ArmPose reach_arm(const Vec3& target, double upper, double lower, double swivel_deg);
LegPose reach_leg(const Vec3& target, double upper, double lower);

// Where the hand or foot of those angles is (the forward kinematics), for tests.
Vec3 arm_end(const ArmPose& pose, double upper, double lower);
Vec3 leg_end(const LegPose& pose, double upper, double lower);

}  // namespace ps
