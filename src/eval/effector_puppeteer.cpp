#include "eval/effector_puppeteer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "eval/limb_ik.hpp"
#include "features/body_features.hpp"
#include "puppet/retarget.hpp"

namespace ps {
namespace {

using FJ = FeatureJoint;

// Per limb (left arm, right arm, left leg, right leg): root, middle and end joints.
constexpr std::array<std::array<FJ, 3>, kPuppetLimbCount> kChains = {{
    {FJ::left_shoulder, FJ::left_elbow, FJ::left_hand},
    {FJ::right_shoulder, FJ::right_elbow, FJ::right_hand},
    {FJ::left_hip, FJ::left_knee, FJ::left_foot},
    {FJ::right_hip, FJ::right_knee, FJ::right_foot}}};

// The puppet's joint limits as this puppeteer knows them, degrees, take column order.
constexpr std::array<std::array<double, 2>, kPuppetAngleCount> kLimits = {{
    {-95, 110}, {-70, 140}, {-90, 90}, {0, 145},
    {-95, 110}, {-70, 140}, {-90, 90}, {0, 145},
    {-35, 120}, {-30, 70}, {0, 140},
    {-35, 120}, {-30, 70}, {0, 140}}};

double radians(double deg) { return deg * std::numbers::pi / 180.0; }
Quat about(const Vec3& axis, double deg) { return Quat(Eigen::AngleAxisd(radians(deg), axis)); }

Vec3 joint(const FeatureMatrix& features, int frame, FJ j) {
  const int c = 3 * static_cast<int>(j);
  return Vec3(features(frame, c), features(frame, c + 1), features(frame, c + 2));
}

// The human torso's frame in the body frame (columns: left, up, forward), from its
// shoulders and hips.
Mat3 torso_frame(const FeatureMatrix& f, int frame) {
  const Vec3 left = ((joint(f, frame, FJ::left_shoulder) - joint(f, frame, FJ::right_shoulder)) +
                     (joint(f, frame, FJ::left_hip) - joint(f, frame, FJ::right_hip))).normalized();
  Vec3 up = 0.5 * (joint(f, frame, FJ::left_shoulder) + joint(f, frame, FJ::right_shoulder)) -
            0.5 * (joint(f, frame, FJ::left_hip) + joint(f, frame, FJ::right_hip));
  up = (up - up.dot(left) * left).normalized();
  Mat3 m;
  m.col(0) = left;
  m.col(1) = up;
  m.col(2) = left.cross(up);
  return m;
}

void set_arm(PuppetPose& pose, int limb, const ArmPose& a) {
  const int base = limb == 0 ? 0 : 4;
  puppet_angle(pose, base) = a.abd, puppet_angle(pose, base + 1) = a.flex;
  puppet_angle(pose, base + 2) = a.twist, puppet_angle(pose, base + 3) = a.elbow;
}
void set_leg(PuppetPose& pose, int limb, const LegPose& l) {
  const int base = limb == 2 ? 8 : 11;
  puppet_angle(pose, base) = l.flex, puppet_angle(pose, base + 1) = l.abd, puppet_angle(pose, base + 2) = l.knee;
}
int first_angle(int limb) { return std::array{0, 4, 8, 11}[static_cast<std::size_t>(limb)]; }
int angle_count(int limb) { return limb < 2 ? 4 : 3; }

}  // namespace

std::string_view level_name(PuppeteerLevel level) {
  static constexpr std::array<std::string_view, kPuppeteerLevelCount> names = {"careful", "novice", "loose"};
  return names[static_cast<std::size_t>(level)];
}

EffectorPuppeteerSettings EffectorPuppeteerSettings::for_level(PuppeteerLevel level) {
  EffectorPuppeteerSettings s;
  if (level == PuppeteerLevel::novice) {
    s.min_limbs = 1, s.max_limbs = 2;
    s.reach_min = 0.55, s.reach_max = 0.95;
    s.range_min = 0.5, s.range_max = 1.0;
    s.effector_bias = 0.12;
    s.swivel_max_deg = 80;
    s.calibration_offset_deg = 7, s.calibration_gain = 0.08;
    s.timing.max_holds = 3, s.timing.hold_max_s = 1.0, s.timing.max_false_starts = 2;
    s.timing.speed_min = 0.55, s.timing.speed_max = 1.5;
    s.timing.reorder_probability = 0.25;
  } else if (level == PuppeteerLevel::loose) {
    s.timing.reorder_probability = 1;
  }
  return s;
}

Status EffectorPuppeteerSettings::validate() const {
  auto fail = [](const char* what) { return make_error(ErrorKind::usage, "effector puppeteer setting {}", what); };
  if (!(stage_probability >= 0 && stage_probability <= 1)) return fail("stage_probability must lie in [0, 1]");
  if (!(min_limbs >= 1 && min_limbs <= max_limbs && max_limbs <= kPuppetLimbCount)) {
    return fail("limbs must satisfy 1 <= min_limbs <= max_limbs <= 4");
  }
  if (!(reach_min > 0 && reach_min <= reach_max && reach_max <= 2)) return fail("reach factors must lie in (0, 2], min <= max");
  if (!(range_min > 0 && range_min <= range_max && range_max <= 2)) return fail("range factors must lie in (0, 2], min <= max");
  if (!(effector_bias >= 0 && effector_bias <= 0.5)) return fail("effector_bias must lie in [0, 0.5]");
  if (!(swivel_max_deg >= 0 && swivel_max_deg <= 180)) return fail("swivel_max_deg must lie in [0, 180]");
  if (!(lean_kept_min >= 0 && lean_kept_min <= 1)) return fail("lean_kept_min must lie in [0, 1]");
  if (!(heading_drift_deg >= 0 && wobble_deg >= 0 && pot_noise_deg >= 0 && calibration_offset_deg >= 0 &&
        sensor_noise_deg >= 0 && calibration_gain >= 0 && calibration_gain < 0.5)) {
    return fail("noise levels must be non-negative (calibration_gain below 0.5)");
  }
  if (!(rate_hz >= 10 && rate_hz <= 1000)) return fail("rate_hz must lie in [10, 1000]");
  if (!(drop_fraction >= 0 && drop_fraction < 0.5)) return fail("drop_fraction must lie in [0, 0.5)");
  return timing.validate();
}

Expected<EffectorPerformance> perform_effectors(const Clip& target, const EffectorPuppeteerSettings& settings,
                                                std::uint64_t seed, const JointMapping* mapping) {
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  if (target.frames < 2 || !(target.fps > 0)) {
    return file_error(ErrorKind::bad_input, target.source, "a performance needs at least 2 frames at a positive rate");
  }
  auto extractor = FeatureExtractor::create(target.skeleton, mapping);
  if (!extractor) return extractor.take_error();
  const FeatureMatrix features = extractor->run(target);  // body-centred joint positions
  const int frames = target.frames;
  SeededRandom random(seed);
  EffectorPerformance result;
  Performance& out = result.performance;
  out.hold = random.uniform() < settings.stage_probability ? PuppetHold::stage : PuppetHold::hand;
  const bool stage = out.hold == PuppetHold::stage;

  // End-effector targets per limb and frame: from the shoulder or hip, in the torso's
  // frame in the hand, in the upright body's on a stage; the right side mirrored.
  std::array<std::vector<Vec3>, kPuppetLimbCount> targets;
  std::array<double, kPuppetLimbCount> upper{}, lower{};
  std::vector<Mat3> torsos(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) torsos[static_cast<std::size_t>(f)] = torso_frame(features, f);
  std::array<double, kPuppetLimbCount> activity{};
  for (int limb = 0; limb < kPuppetLimbCount; ++limb) {
    const auto& [root, middle, end] = kChains[static_cast<std::size_t>(limb)];
    upper[limb] = (joint(features, 0, middle) - joint(features, 0, root)).norm();
    lower[limb] = (joint(features, 0, end) - joint(features, 0, middle)).norm();
    if (!(upper[limb] > 1e-3 && lower[limb] > 1e-3)) {
      return file_error(ErrorKind::bad_input, target.source, "the {} has a zero-length bone", puppet_limb_name(limb));
    }
    Vec3 mean = Vec3::Zero();
    for (int f = 0; f < frames; ++f) {
      Vec3 e = joint(features, f, end) - joint(features, f, root);
      if (!stage) e = torsos[static_cast<std::size_t>(f)].transpose() * e;
      if (limb % 2 == 1) e.x() = -e.x();
      targets[limb].push_back(e);
      mean += e;
    }
    mean /= frames;
    for (const Vec3& e : targets[limb]) activity[limb] += (e - mean).squaredNorm() / (upper[limb] + lower[limb]);
  }

  // Which limbs are performed: the most active ones; the rest holds the pose of the
  // middle of the target.
  const int performed = settings.min_limbs + static_cast<int>(random.uniform() * (settings.max_limbs - settings.min_limbs + 1));
  std::array<int, kPuppetLimbCount> order = {0, 1, 2, 3};
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return activity[a] > activity[b]; });
  std::array<bool, kPuppetLimbCount> moved{};
  for (int k = 0; k < performed; ++k) moved[order[k]] = true;
  if (performed < kPuppetLimbCount) {
    for (int k = 0; k < performed; ++k) out.moved_limbs.push_back(order[k]);
  }

  // Poses per target frame: targets scaled and biased, limbs reached with the
  // puppeteer's own elbow swivel.
  std::vector<PuppetPose> poses(static_cast<std::size_t>(frames));
  const int middle_frame = frames / 2;
  for (int limb = 0; limb < kPuppetLimbCount; ++limb) {
    auto& e = targets[limb];
    Vec3 mean = Vec3::Zero();
    for (const Vec3& v : e) mean += v;
    mean /= frames;
    const double reach = random.uniform(settings.reach_min, settings.reach_max);
    const double length = upper[limb] + lower[limb];
    const Vec3 bias = settings.effector_bias * length * Vec3(random.normal(), random.normal(), random.normal());
    const double swivel = random.uniform(-settings.swivel_max_deg, settings.swivel_max_deg);
    // A moved elbow also wanders about its swivel; a held one stays put.
    const double swivel_sway = random.uniform(0.0, 0.3 * settings.swivel_max_deg) * (moved[limb] ? 1.0 : 0.0);
    for (int f = 0; f < frames; ++f) {
      const Vec3 source = moved[limb] ? e[static_cast<std::size_t>(f)] : e[static_cast<std::size_t>(middle_frame)];
      const Vec3 goal = mean + reach * (source - mean) + bias;
      PuppetPose& pose = poses[static_cast<std::size_t>(f)];
      if (limb < 2) {
        const double s = swivel + swivel_sway * std::sin(2.0 * std::numbers::pi * f / std::max(frames, 2));
        set_arm(pose, limb, reach_arm(goal, upper[limb], lower[limb], s));
      } else {
        set_leg(pose, limb, reach_leg(goal, upper[limb], lower[limb]));
      }
    }
  }
  // Angles unwrapped, each joint's range scaled about its mean, the puppet's limits.
  for (int f = 1; f < frames; ++f) {
    for (int a = 0; a < kPuppetAngleCount; ++a) {
      double& angle = puppet_angle(poses[static_cast<std::size_t>(f)], a);
      angle += 360.0 * std::round((puppet_angle(poses[static_cast<std::size_t>(f - 1)], a) - angle) / 360.0);
    }
  }
  for (int limb = 0; limb < kPuppetLimbCount; ++limb) {
    for (int a = first_angle(limb); a < first_angle(limb) + angle_count(limb); ++a) {
      double mean = 0;
      for (const auto& pose : poses) mean += puppet_angle(pose, a);
      mean /= frames;
      const double range = random.uniform(settings.range_min, settings.range_max);
      const auto& limit = kLimits[static_cast<std::size_t>(a)];
      for (auto& pose : poses) {
        double& angle = puppet_angle(pose, a);
        angle = std::clamp(mean + range * (angle - mean), limit[0], limit[1]);
      }
    }
  }

  // The torso: upright on a stage; in the hand part of the actor's lean (held at the
  // middle pose when the hands are busy with single limbs), a heading of its own.
  const double lean = random.uniform(settings.lean_kept_min, 1.0);
  const double heading0 = random.uniform(-180.0, 180.0);
  const double drift = random.uniform(-settings.heading_drift_deg, settings.heading_drift_deg);
  std::array<double, 3> phase{};
  for (double& p : phase) p = random.uniform(0.0, 2.0 * std::numbers::pi);
  for (int f = 0; f < frames; ++f) {
    PuppetPose& pose = poses[static_cast<std::size_t>(f)];
    if (stage) {
      pose.torso = Quat::Identity();
      continue;
    }
    const int source = out.moved_limbs.empty() ? f : middle_frame;
    const Quat actor(torsos[static_cast<std::size_t>(source)]);
    const double t = static_cast<double>(f) / frames;
    const Vec3 wobble(std::sin(3.0 * t + phase[0]), std::sin(2.3 * t + phase[1]), std::sin(1.9 * t + phase[2]));
    pose.torso = (about(Vec3::UnitY(), heading0 + drift * t) * Quat::Identity().slerp(lean, actor) *
                  about(wobble.normalized(), settings.wobble_deg * wobble.norm() / std::sqrt(3.0)))
                     .normalized();
    if (f > 0 && pose.torso.dot(poses[static_cast<std::size_t>(f - 1)].torso) < 0) pose.torso.coeffs() *= -1.0;
  }

  // Time structure, calibration, sampling.
  const double length_s = (frames - 1) / target.fps;
  result.timing = make_time_structure(length_s, settings.timing, random);
  const double duration_s = result.timing.duration_s();
  out.time_scale = duration_s / length_s;
  std::array<double, kPuppetAngleCount> offset{}, gain{};
  for (int a = 0; a < kPuppetAngleCount; ++a) {
    offset[static_cast<std::size_t>(a)] = settings.calibration_offset_deg * random.normal();
    gain[static_cast<std::size_t>(a)] = 1.0 + settings.calibration_gain * random.normal();
  }
  auto pose_at = [&](double t) {
    const double x = std::clamp(t * target.fps, 0.0, static_cast<double>(frames - 1));
    const int lo = std::min(static_cast<int>(x), frames - 2);
    return interpolate_pose(poses[static_cast<std::size_t>(lo)], poses[static_cast<std::size_t>(lo + 1)], x - lo);
  };
  const double period = 1.0 / settings.rate_hz;
  const int nominal = std::max(2, static_cast<int>(std::floor(duration_s / period)) + 1);
  Take& take = out.take;
  take.source = "simulated puppeteer (effectors)";
  for (int k = 0; k < nominal; ++k) {
    const bool edge = k == 0 || k == nominal - 1;
    if (!edge && random.uniform() < settings.drop_fraction) continue;
    const double u = std::min(k * period, duration_s);
    if (!take.times_s.empty() && u <= take.times_s.back()) continue;
    const TimeSample shown = result.timing.at(u);
    PuppetPose pose = interpolate_pose(pose_at(shown.a_s), pose_at(shown.b_s), shown.mix);
    for (int a = 0; a < kPuppetAngleCount; ++a) {
      const auto i = static_cast<std::size_t>(a);
      puppet_angle(pose, a) = gain[i] * puppet_angle(pose, a) + offset[i] + settings.pot_noise_deg * random.normal();
    }
    if (!stage) {
      const Vec3 noise(random.normal(), random.normal(), random.normal());
      pose.torso = (pose.torso * about(noise.normalized(), settings.sensor_noise_deg * noise.norm())).normalized();
    }
    take.times_s.push_back(u);
    take.poses.push_back(pose);
  }
  if (auto valid = validate_take(take); !valid) return valid.take_error();
  return result;
}

}  // namespace ps
