#include "eval/puppeteer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "eval/measure.hpp"
#include "puppet/retarget.hpp"

namespace ps {
namespace {

// The angles of each puppet limb, in take column order.
constexpr std::array<std::array<int, 4>, kPuppetLimbCount> kLimbAngles = {{
    {0, 1, 2, 3}, {4, 5, 6, 7}, {8, 9, 10, -1}, {11, 12, 13, -1}}};
constexpr std::array<std::string_view, kPuppetLimbCount> kLimbNames = {"left_arm", "right_arm",
                                                                      "left_leg", "right_leg"};
constexpr std::array<int, 2> kTwists = {2, 6};
constexpr std::array<int, 4> kBends = {3, 7, 10, 13};

// What the puppet's joints allow, degrees, per angle in column order: shoulders abd,
// flex, twist, elbow; hips flex, abd, knee. Narrower than a human's: the shoulder
// cannot reach straight overhead or far behind, the hip barely extends backwards.
constexpr std::array<std::array<double, 2>, kPuppetAngleCount> kPuppetRange = {{
    {-90, 100}, {-60, 130}, {-80, 80}, {0, 140},
    {-90, 100}, {-60, 130}, {-80, 80}, {0, 140},
    {-30, 115}, {-25, 60}, {0, 135},
    {-30, 115}, {-25, 60}, {0, 135}}};

double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }

Quat small_rotation(const Vec3& angles_deg) {
  return Quat(Eigen::AngleAxisd(deg_to_rad(angles_deg.norm()),
                                angles_deg.norm() > 0 ? Vec3(angles_deg.normalized()) : Vec3::UnitY()));
}

Quat heading(double deg) { return Quat(Eigen::AngleAxisd(deg_to_rad(deg), Vec3::UnitY())); }

// The torso rotation split into the swing that tilts the torso's up axis and the
// rest, a turn about the torso's up axis: q = swing * turn.
std::pair<Quat, Quat> swing_turn(const Quat& q) {
  const Quat swing = Quat::FromTwoVectors(Vec3::UnitY(), q * Vec3::UnitY());
  return {swing, swing.conjugate() * q};
}

std::vector<double> angle_means(const Take& take) {
  std::vector<double> mean(kPuppetAngleCount, 0.0);
  for (const auto& pose : take.poses) {
    for (int a = 0; a < kPuppetAngleCount; ++a) mean[static_cast<std::size_t>(a)] += puppet_angle(pose, a);
  }
  for (double& m : mean) m /= static_cast<double>(take.samples());
  return mean;
}

// How much each limb moves: the summed standard deviation of its angles (twist left
// out: it is what the puppeteer controls least).
std::array<double, kPuppetLimbCount> limb_activity(const Take& take, const std::vector<double>& mean) {
  std::array<double, kPuppetLimbCount> activity{};
  for (int limb = 0; limb < kPuppetLimbCount; ++limb) {
    for (int a : kLimbAngles[static_cast<std::size_t>(limb)]) {
      if (a < 0 || a == kTwists[0] || a == kTwists[1]) continue;
      double sum = 0;
      for (const auto& pose : take.poses) {
        const double d = puppet_angle(pose, a) - mean[static_cast<std::size_t>(a)];
        sum += d * d;
      }
      activity[static_cast<std::size_t>(limb)] += std::sqrt(sum / take.samples());
    }
  }
  return activity;
}

}  // namespace

std::string_view hold_name(PuppetHold hold) {
  static constexpr std::array<std::string_view, kPuppetHoldCount> names = {"hand", "stage", "strap"};
  return names[static_cast<std::size_t>(hold)];
}

std::string_view puppet_limb_name(int limb) { return kLimbNames[static_cast<std::size_t>(limb)]; }

Status PuppeteerSettings::validate() const {
  auto fail = [](const char* what) { return make_error(ErrorKind::usage, "puppeteer setting {}", what); };
  auto probability = [](double p) { return p >= 0 && p <= 1; };
  if (!probability(partial_probability)) return fail("partial_probability must lie in [0, 1]");
  if (!probability(hand_probability) || !probability(stage_probability) ||
      hand_probability + stage_probability > 1) {
    return fail("hand and stage probabilities must lie in [0, 1] and add up to at most 1");
  }
  if (!(time_scale_min > 0 && time_scale_min <= time_scale_max)) return fail("time scales must be positive, min <= max");
  if (!(max_trim >= 0 && max_trim < 0.45)) return fail("max_trim must lie in [0, 0.45)");
  if (!(amplitude_min > 0 && amplitude_min <= amplitude_max)) return fail("amplitudes must be positive, min <= max");
  if (!(bend_error >= 0 && bend_error < 1)) return fail("bend_error must lie in [0, 1)");
  if (!probability(twist_kept_max)) return fail("twist_kept_max must lie in [0, 1]");
  if (!(pot_noise_deg >= 0 && calibration_offset_deg >= 0 && calibration_gain >= 0 && calibration_gain < 0.5 &&
        hand_wobble_deg >= 0 && sensor_noise_deg >= 0)) {
    return fail("noise levels must be non-negative (calibration_gain below 0.5)");
  }
  if (!(rate_hz >= 10 && rate_hz <= 1000)) return fail("rate_hz must lie in [10, 1000]");
  if (!(jitter >= 0 && jitter < 0.5)) return fail("jitter must lie in [0, 0.5)");
  if (!(drop_fraction >= 0 && drop_fraction < 0.5)) return fail("drop_fraction must lie in [0, 0.5)");
  return ok();
}

Expected<Performance> perform(const Clip& target, const PuppeteerSettings& settings, std::uint64_t seed,
                              const JointMapping* mapping) {
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  auto fitted = take_from_human_clip(target, mapping);
  if (!fitted) return fitted.take_error();
  Take base = std::move(*fitted);
  SeededRandom random(seed);
  Performance out;

  // Style: how the puppet is held, which limbs are performed.
  const double style = random.uniform();
  out.hold = style < settings.hand_probability ? PuppetHold::hand
             : style < settings.hand_probability + settings.stage_probability ? PuppetHold::stage
                                                                            : PuppetHold::strap;
  const std::vector<double> mean = angle_means(base);
  const bool partial = random.uniform() < settings.partial_probability;
  if (partial) {
    const auto activity = limb_activity(base, mean);
    std::array<int, kPuppetLimbCount> order = {0, 1, 2, 3};
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return activity[static_cast<std::size_t>(a)] > activity[static_cast<std::size_t>(b)];
    });
    out.moved_limbs.push_back(order[0]);
    if (random.uniform() < 0.5) out.moved_limbs.push_back(order[1]);
  }
  auto moved = [&](int limb) {
    return !partial || std::find(out.moved_limbs.begin(), out.moved_limbs.end(), limb) != out.moved_limbs.end();
  };

  // Angles: held limbs at their mean, performed ones scaled about it; twist mostly
  // lost; bends off; the puppet's range.
  std::array<double, kPuppetAngleCount> scale{};
  for (int limb = 0; limb < kPuppetLimbCount; ++limb) {
    const double amplitude = moved(limb) ? random.uniform(settings.amplitude_min, settings.amplitude_max) : 0.0;
    for (int a : kLimbAngles[static_cast<std::size_t>(limb)]) {
      if (a >= 0) scale[static_cast<std::size_t>(a)] = amplitude;
    }
  }
  std::array<double, kPuppetAngleCount> factor;
  factor.fill(1.0);
  for (int a : kBends) factor[static_cast<std::size_t>(a)] = 1.0 + random.uniform(-settings.bend_error, settings.bend_error);
  for (int a : kTwists) factor[static_cast<std::size_t>(a)] = random.uniform(0.0, settings.twist_kept_max);
  for (auto& pose : base.poses) {
    for (int a = 0; a < kPuppetAngleCount; ++a) {
      const auto i = static_cast<std::size_t>(a);
      const double value = factor[i] * (mean[i] + scale[i] * (puppet_angle(pose, a) - mean[i]));
      puppet_angle(pose, a) = std::clamp(value, kPuppetRange[i][0], kPuppetRange[i][1]);
    }
  }

  // Timing: the part of the target performed, how fast, how unevenly.
  const double length_s = base.times_s.back() - base.times_s.front();
  const double trim_start = random.uniform(0.0, settings.max_trim) * length_s;
  const double trim_end = random.uniform(0.0, settings.max_trim) * length_s;
  const double performed_s = length_s - trim_start - trim_end;
  out.time_scale = random.uniform(settings.time_scale_min, settings.time_scale_max);
  const double duration_s = performed_s * out.time_scale;
  const double warp = random.uniform(-0.12, 0.12);  // |2 pi warp| < 1 keeps time monotone
  auto source_time = [&](double u) {
    const double phase = u / duration_s;
    return base.times_s.front() + trim_start +
           performed_s * (phase + warp * std::sin(2.0 * std::numbers::pi * phase) / (2.0 * std::numbers::pi));
  };

  // Torso and sensor.
  const double heading_offset = random.uniform(-180.0, 180.0);
  const double heading_drift = random.uniform(-20.0, 20.0);
  std::array<double, 6> wobble_phase;
  for (double& p : wobble_phase) p = random.uniform(0.0, 2.0 * std::numbers::pi);
  Quat held_torso = base.poses.front().torso;  // mean orientation for a still body
  {
    Eigen::Vector4d sum = Eigen::Vector4d::Zero();
    for (const auto& pose : base.poses) {
      Eigen::Vector4d c = pose.torso.coeffs();
      if (c.dot(held_torso.coeffs()) < 0) c = -c;
      sum += c;
    }
    held_torso.coeffs() = sum.normalized();
  }
  auto torso = [&](const Quat& actor, double u) {
    const Quat source = partial ? held_torso : actor;
    switch (out.hold) {
      case PuppetHold::stage:
        return Quat::Identity();
      case PuppetHold::strap: {
        // The performer bends only part of the way the actor did while working the limbs.
        const auto [swing, turn] = swing_turn(source);
        return Quat(heading(heading_offset) * Quat::Identity().slerp(0.5, swing) * turn);
      }
      case PuppetHold::hand:
        break;
    }
    const double t = u / std::max(duration_s, 1e-9);
    const double w = settings.hand_wobble_deg;
    const Vec3 wobble(w * std::sin(2.1 * t + wobble_phase[0]) * std::sin(0.7 * t + wobble_phase[3]),
                      w * std::sin(1.3 * t + wobble_phase[1]) * std::sin(0.9 * t + wobble_phase[4]),
                      w * std::sin(1.7 * t + wobble_phase[2]) * std::sin(0.5 * t + wobble_phase[5]));
    return Quat(heading(heading_offset + heading_drift * t) * source * small_rotation(wobble));
  };

  // Calibration error per pot.
  std::array<double, kPuppetAngleCount> offset{}, gain{};
  for (int a = 0; a < kPuppetAngleCount; ++a) {
    offset[static_cast<std::size_t>(a)] = settings.calibration_offset_deg * random.normal();
    gain[static_cast<std::size_t>(a)] = 1.0 + settings.calibration_gain * random.normal();
  }

  // Sampling at the device rate with jitter and drops.
  const double period = 1.0 / settings.rate_hz;
  const int nominal = std::max(2, static_cast<int>(std::floor(duration_s / period)) + 1);
  Take& take = out.take;
  take.source = "simulated puppeteer";
  for (int k = 0; k < nominal; ++k) {
    const bool edge = k == 0 || k == nominal - 1;
    if (!edge && random.uniform() < settings.drop_fraction) continue;
    double u = k * period + (edge ? 0.0 : settings.jitter * period * random.uniform(-1.0, 1.0));
    u = std::min(u, duration_s);
    if (!take.times_s.empty() && u <= take.times_s.back()) continue;
    // The actor's pose at the source time.
    const double t = source_time(u);
    const auto& times = base.times_s;
    auto next = std::upper_bound(times.begin(), times.end(), t);
    const std::size_t hi = std::min<std::size_t>(static_cast<std::size_t>(next - times.begin()), times.size() - 1);
    const std::size_t lo = hi == 0 ? 0 : hi - 1;
    const double span = times[hi] - times[lo];
    const double frac = span > 0 ? std::clamp((t - times[lo]) / span, 0.0, 1.0) : 0.0;
    PuppetPose pose = interpolate_pose(base.poses[lo], base.poses[hi], frac);
    for (int a = 0; a < kPuppetAngleCount; ++a) {
      const auto i = static_cast<std::size_t>(a);
      puppet_angle(pose, a) = gain[i] * puppet_angle(pose, a) + offset[i] + settings.pot_noise_deg * random.normal();
    }
    const Vec3 noise(random.normal(), random.normal(), random.normal());
    pose.torso = (torso(pose.torso, u) * small_rotation(settings.sensor_noise_deg * noise)).normalized();
    take.times_s.push_back(u);
    take.poses.push_back(pose);
  }
  if (auto valid = validate_take(take); !valid) return valid.take_error();
  return out;
}

}  // namespace ps
