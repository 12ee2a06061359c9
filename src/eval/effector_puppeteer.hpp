// A second simulated puppeteer, built from a different model than the first
// (puppeteer.hpp, which starts from the target's joint angles). This one starts from
// where the target's hands and feet are, as a person watching the motion would (the
// paper, section 3: people convey end-effector positions, not joint angles), and
// poses the puppet's limbs with a two-bone inverse kinematics so that its hands and
// feet land roughly there:
// - end-effector targets relative to the shoulder or hip, in the torso's frame (in
//   the hand) or in the upright body's (on a stage, where the torso cannot lean or
//   turn: "rotational motion cannot be expressed"); each limb's targets shrunk or
//   exaggerated about their mean and offset by a constant bias;
// - the elbow's swivel about the shoulder-hand line is the puppeteer's own, not the
//   actor's, so the upper arm's twist and direction are wrong by construction;
// - each joint's range of motion is shrunk or exaggerated about its mean, then
//   clamped to what the puppet's joints allow;
// - the time structure of time_structure.hpp: parts repeated, skipped or swapped,
//   poses held, false starts, uneven speed;
// - a careful level (every limb, small errors) and a novice one (one or two limbs,
//   the rest held, smaller range, larger bias, more timing distortion);
// - pot noise, calibration offsets and gains, sensor noise, 60 Hz with drops.
// Seeded with the portable generator of measure.hpp.
#pragma once

#include <cstdint>
#include <string_view>

#include "eval/puppeteer.hpp"
#include "eval/time_structure.hpp"

namespace ps {

enum class PuppeteerLevel : int { careful = 0, novice, loose };
constexpr int kPuppeteerLevelCount = 3;
std::string_view level_name(PuppeteerLevel level);

struct EffectorPuppeteerSettings {
  double stage_probability = 0.5;  // else held in the hand
  // How many limbs are performed (the most active ones); the rest is held.
  int min_limbs = 4, max_limbs = 4;
  // Each limb's end-effector targets scaled about their mean by a factor in this range.
  double reach_min = 0.85, reach_max = 1.1;
  // Each joint's angles scaled about their mean by a factor in this range.
  double range_min = 0.85, range_max = 1.15;
  // A constant offset of each end-effector target, per axis, in limb lengths (std).
  double effector_bias = 0.04;
  // The elbows' swivel, off a natural elbow-down one by up to this (degrees).
  double swivel_max_deg = 50;
  // In the hand: the share of the torso's lean kept, at least this; heading drift
  // and wobble (degrees).
  double lean_kept_min = 0.6;
  double heading_drift_deg = 15, wobble_deg = 5;
  // Pots and sensor: noise (degrees), calibration offset std (degrees) and gain std.
  double pot_noise_deg = 0.7, calibration_offset_deg = 3, calibration_gain = 0.04;
  double sensor_noise_deg = 1;
  double rate_hz = 60, drop_fraction = 0.02;
  TimingSettings timing;

  Status validate() const;
  static EffectorPuppeteerSettings for_level(PuppeteerLevel level);
};

struct EffectorPerformance {
  Performance performance;  // moved_limbs empty: the whole body
  TimeStructure timing;
};

// Performs `target` (at least 2 frames). Errors for bad settings or a clip whose
// joints cannot be found.
Expected<EffectorPerformance> perform_effectors(const Clip& target, const EffectorPuppeteerSettings& settings,
                                                std::uint64_t seed, const JointMapping* mapping = nullptr);

}  // namespace ps
