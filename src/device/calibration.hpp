// Calibration of a puppet: raw pot readings to the spec's degrees, and the mounting
// of the orientation sensor (the paper, section 3). Stored as versioned JSON:
//
//   {"format": "puppetsearch-calibration", "version": 1,
//    "device": {"name": "puppet", "id": 1},
//    "pots": [{"name": "l_shoulder_abd", "offset_raw": 8184, "gain_deg_per_count": 0.0165,
//              "sign": 1}, ... 14 entries in take-column order],
//    "orientation_offset": {"w": 1, "x": 0, "y": 0, "z": 0}}
//
// Per pot: angle_deg = sign * gain_deg_per_count * (raw - offset_raw), so offset_raw
// is the reading in the T-pose and gain is always positive. Torso: the sensor's
// quaternion q (sensor to world) becomes q * orientation_offset, chosen so that the
// upright T-pose reads as a rotation about the world's up axis only (its heading).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "device/puppet_protocol.h"
#include "puppet/puppet_model.hpp"

namespace ps {

constexpr int kCalibrationVersion = 1;
constexpr int kPotCount = static_cast<int>(PUPPET_POT_COUNT);
static_assert(kPotCount == kPuppetAngleCount);

// A 270-degree pot read over the full scale: what an uncalibrated puppet is assumed
// to have, and the scale the warnings compare against.
constexpr double kNominalGainDegPerCount = 270.0 / PUPPET_POT_FULL_SCALE;

struct PotCalibration {
  double offset_raw = PUPPET_POT_FULL_SCALE / 2.0;    // reading in the T-pose
  double gain_deg_per_count = kNominalGainDegPerCount;  // > 0
  int sign = 1;                                         // +1 or -1
};

struct Calibration {
  std::array<PotCalibration, PUPPET_POT_COUNT> pots{};
  Quat orientation_offset = Quat::Identity();  // torso frame -> sensor frame
  std::string device_name;
  std::uint32_t device_id = 0;

  Status validate() const;

  double angle_deg(int pot, double raw) const;
  double raw(int pot, double angle_deg) const;  // unrounded, unclamped inverse
  // The reading a device would send for this angle: rounded, clamped to 0..full scale.
  std::uint16_t raw_counts(int pot, double angle_deg) const;

  Quat torso(const Quat& sensor) const;  // normalised
  Quat sensor(const Quat& torso) const;  // the inverse

  // A sample as a calibrated pose (quaternion from 1/16384 units; identity when the
  // sample has no usable orientation, see PUPPET_FLAG_IMU_*).
  PuppetPose pose(const puppet_sample& sample) const;
  // The sample a device would send for a pose (inverse of pose(), quantised; flags
  // IMU_PRESENT and ADC_SATURATED set as the firmware would).
  puppet_sample sample(const PuppetPose& pose, std::uint32_t time_us) const;
};

// The quaternion of a sample in floating point, and back (rounded to 1/16384).
Quat sample_quaternion(const puppet_sample& sample);
void set_sample_quaternion(puppet_sample& sample, const Quat& q);

std::string format_calibration(const Calibration& calibration);
Expected<Calibration> parse_calibration(std::string_view text, const std::string& file_name);
Expected<Calibration> read_calibration(const std::filesystem::path& path);
Status write_calibration(const Calibration& calibration, const std::filesystem::path& path);

// What the guided procedure captured: raw readings (each the mean over a still
// moment) in the T-pose, and for each joint those after turning it by +turn_deg.
struct CalibrationReadings {
  std::array<double, PUPPET_POT_COUNT> tpose_raw{};
  Quat tpose_sensor = Quat::Identity();
  // turned_raw[i]: every pot's reading while joint i is turned.
  std::array<std::array<double, PUPPET_POT_COUNT>, PUPPET_POT_COUNT> turned_raw{};
  bool saturated = false;  // a captured sample carried PUPPET_FLAG_ADC_SATURATED
  double turn_deg = 90.0;
};

struct CalibrationResult {
  Calibration calibration;
  std::vector<std::string> warnings;  // one line each: wiring, reversed sign, saturation
};

// offset = T-pose reading, sign and gain from the turn; a pot that did not move keeps
// the nominal gain and sign (and a warning). The orientation offset makes the
// T-pose read as its heading only.
CalibrationResult compute_calibration(const CalibrationReadings& readings);

// The rotation about +Y contained in q (its twist about the up axis).
Quat heading_of(const Quat& q);

}  // namespace ps
