// A simulated puppeteer for evaluating retrieval without human subjects. Given one
// target behaviour (its human motion clip, nothing of the index), it performs a take
// the way section 4 of the paper found real puppet users do:
// - they convey where the hands and feet go, not joint angles: the take starts from
//   the limb directions of the target (take_from_human_clip), then the twist of the
//   upper arm, which nobody controls deliberately, is mostly lost, and elbows and
//   knees bend more or less than the actor's;
// - the puppet's range of motion differs from a human's: angles are clamped to what
//   the puppet's joints allow (kPuppetRange below);
// - the puppet is held in a hand, fixed on a stage or strapped to the body, so its
//   torso orientation is not the actor's: a stage holds it upright, a strap follows
//   the performer's own, smaller bending, a hand wobbles and drifts in heading;
// - two hands move one or two limbs at a time while the rest stays roughly posed;
// - timing differs: slower or faster overall, unevenly within, started late or
//   stopped early; each limb's amplitude is exaggerated or under-played;
// - potentiometers are noisy and calibration is imperfect (offset and gain errors per
//   pot), the orientation sensor drifts, and samples arrive irregularly at 60 Hz with
//   some dropped.
// Every choice is drawn from a portable seeded generator, so a performance depends
// only on the clip, the settings and the seed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "features/feature_joints.hpp"
#include "puppet/take_file.hpp"
#include "skeleton/clip.hpp"

namespace ps {

// How the puppet is held (the paper's control styles).
enum class PuppetHold : int { hand = 0, stage, strap };
constexpr int kPuppetHoldCount = 3;
std::string_view hold_name(PuppetHold hold);

struct PuppeteerSettings {
  // Probability that only one or two limbs are performed, the rest held still.
  double partial_probability = 0.5;
  // Probabilities of holding the puppet in the hand and on a stage (else strapped).
  double hand_probability = 0.4;
  double stage_probability = 0.3;
  // The performance lasts the target's duration times a factor in this range.
  double time_scale_min = 0.75, time_scale_max = 1.35;
  // Up to this fraction of the target is missed at each end (started late, stopped early).
  double max_trim = 0.1;
  // Each limb's motion about its mean pose is scaled by a factor in this range.
  double amplitude_min = 0.7, amplitude_max = 1.15;
  // Elbow and knee flexion scaled by 1 +- this (end effectors matter, not angles).
  double bend_error = 0.2;
  // What is left of the upper arm's twist (the rest is lost): a fraction in [0, this].
  double twist_kept_max = 0.5;
  // Pot noise (white, degrees) and calibration errors per pot (offset std in degrees,
  // relative gain std).
  double pot_noise_deg = 0.7;
  double calibration_offset_deg = 4.0;
  double calibration_gain = 0.06;
  // Hand-held wobble (degrees, slow) and sensor noise (degrees, white).
  double hand_wobble_deg = 8.0;
  double sensor_noise_deg = 1.0;
  // Sampling: nominal rate, jitter as a fraction of the period, dropped fraction.
  double rate_hz = 60.0;
  double jitter = 0.2;
  double drop_fraction = 0.02;

  Status validate() const;
};

// What the puppeteer chose, for reports.
struct Performance {
  Take take;
  PuppetHold hold = PuppetHold::hand;
  std::vector<int> moved_limbs;  // empty: the whole body; else indices of kPuppetLimbs
  double time_scale = 1;
};

// The puppet's limbs as the puppeteer sees them: left arm, right arm, left leg, right leg.
constexpr int kPuppetLimbCount = 4;
std::string_view puppet_limb_name(int limb);

// Performs `target` (a behaviour's human motion, at least 2 frames). Errors only for a
// clip that cannot be fitted.
Expected<Performance> perform(const Clip& target, const PuppeteerSettings& settings,
                              std::uint64_t seed,
                              const JointMapping* mapping = nullptr);

}  // namespace ps
