// Calibration: the file format (and a frozen version-1 file), raw <-> angle round
// trips, and the computation from the guided procedure's readings.
#include "device/calibration.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <random>

#include <nlohmann/json.hpp>

#include "core/file.hpp"
#include "device/device_test_util.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

std::string good_text() { return format_calibration(test::test_calibration()); }

void expect_error(const std::string& text, const std::string& fragment) {
  auto parsed = parse_calibration(text, "calib.json");
  ASSERT_FALSE(parsed) << fragment;
  EXPECT_EQ(parsed.error().kind, ErrorKind::bad_input);
  EXPECT_EQ(parsed.error().file, "calib.json");
  EXPECT_NE(parsed.error().message.find(fragment), std::string::npos) << parsed.error().message;
}

TEST(Calibration, BadFilesAreRefusedWithReasons) {
  expect_error("{", "not valid JSON");
  expect_error("[]", "not a calibration file");
  const auto good = nlohmann::json::parse(good_text());
  auto edited = [&](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = good;
    edit(j);
    return j.dump();
  };
  expect_error(edited([](auto& j) { j["version"] = 2; }), "version 2 is not supported");
  expect_error(edited([](auto& j) { j["pots"][1]["name"] = "l_shoulder_twist"; }),
               "pots[1]: \"name\" must be \"l_shoulder_flex\"");
  expect_error(edited([](auto& j) { j["pots"][4]["sign"] = 0; }), "sign +1 or -1");
  expect_error(edited([](auto& j) { j["pots"][4]["sign"] = "up"; }), "needs numbers");
  expect_error(edited([](auto& j) { j["pots"][6]["gain_deg_per_count"] = -0.02; }), "gain_deg_per_count > 0");
  expect_error(edited([](auto& j) { j["orientation_offset"].erase("w"); }), "orientation_offset");
  expect_error(edited([](auto& j) { j["orientation_offset"]["w"] = 3; }), "unit quaternion");
  auto json = good;
  json["pots"].erase(json["pots"].begin());
  expect_error(json.dump(), "14 entries");
}

TEST(Calibration, FileRoundTripsExactly) {
  const Calibration c = test::test_calibration();
  auto back = parse_calibration(format_calibration(c), "x.json");
  ASSERT_TRUE(back) << back.error().describe();
  for (int i = 0; i < kPotCount; ++i) {
    EXPECT_EQ(back->pots[i].offset_raw, c.pots[i].offset_raw);
    EXPECT_EQ(back->pots[i].gain_deg_per_count, c.pots[i].gain_deg_per_count);
    EXPECT_EQ(back->pots[i].sign, c.pots[i].sign);
  }
  EXPECT_LT(back->orientation_offset.angularDistance(c.orientation_offset), 1e-12);
  EXPECT_EQ(back->device_name, "test puppet");
  EXPECT_EQ(back->device_id, 7u);
}

// A version-1 file written once and kept: later versions must still read it.
TEST(Calibration, FrozenVersion1FileStillReads) {
  auto c = read_calibration(test::source_dir() / "tests/device/data/calibration_v1.json");
  ASSERT_TRUE(c) << c.error().describe();
  EXPECT_EQ(c->device_name, "puppet-1");
  EXPECT_EQ(c->device_id, 305419896u);
  EXPECT_DOUBLE_EQ(c->pots[0].offset_raw, 8012.5);
  EXPECT_DOUBLE_EQ(c->pots[0].gain_deg_per_count, 0.0171);
  EXPECT_EQ(c->pots[3].sign, -1);
  EXPECT_DOUBLE_EQ(c->pots[13].offset_raw, 9100);
  EXPECT_NEAR(c->angle_deg(3, 8000 - 1000), 0.0165 * 1000, 1e-9);  // pot 3: offset 8000, sign -1
  EXPECT_NEAR(c->orientation_offset.w(), 0.9987502603949663, 1e-12);
}

TEST(Calibration, RawToAngleToRawRoundTrips) {
  const Calibration c = test::test_calibration();
  std::mt19937 random(5);
  for (int k = 0; k < 2000; ++k) {
    const int pot = static_cast<int>(random() % kPotCount);
    const double raw = static_cast<double>(random() % (PUPPET_POT_FULL_SCALE + 1));
    EXPECT_NEAR(c.raw(pot, c.angle_deg(pot, raw)), raw, 1e-9);
    EXPECT_EQ(c.raw_counts(pot, c.angle_deg(pot, raw)), static_cast<std::uint16_t>(raw));
  }
  EXPECT_EQ(c.raw_counts(0, 1e6), PUPPET_POT_FULL_SCALE);  // clamped
  EXPECT_EQ(c.raw_counts(0, -1e6), 0);
}

TEST(Calibration, PoseToSampleToPoseWithinQuantisation) {
  const Calibration c = test::test_calibration();
  std::mt19937 random(9);
  std::uniform_real_distribution<double> angle(-150, 150);
  for (int k = 0; k < 200; ++k) {
    PuppetPose pose;
    for (int i = 0; i < kPotCount; ++i) puppet_angle(pose, i) = angle(random);
    pose.torso = Quat(Eigen::AngleAxisd(angle(random) / 50, Vec3(angle(random), angle(random), 1).normalized()));
    const puppet_sample s = c.sample(pose, 1234);
    EXPECT_EQ(s.flags & PUPPET_FLAG_ADC_SATURATED, 0);
    const PuppetPose back = c.pose(s);
    for (int i = 0; i < kPotCount; ++i) {
      EXPECT_NEAR(puppet_angle(back, i), puppet_angle(pose, i), 0.51 * c.pots[i].gain_deg_per_count);
    }
    EXPECT_LT(back.torso.angularDistance(pose.torso), 4.0 / PUPPET_QUAT_SCALE);
  }
}

TEST(Calibration, SamplesWithoutAnOrientationReadUpright) {
  const Calibration c = test::test_calibration();
  puppet_sample s = c.sample(PuppetPose{.torso = Quat(Eigen::AngleAxisd(1.0, Vec3::UnitX()))}, 0);
  s.flags = PUPPET_FLAG_IMU_PRESENT | PUPPET_FLAG_IMU_ERROR;
  EXPECT_LT(c.pose(s).torso.angularDistance(Quat::Identity()), 1e-12);
}

// Readings a device calibrated by `truth` would give in the procedure.
CalibrationReadings readings_for(const Calibration& truth) {
  CalibrationReadings r;
  PuppetPose tpose;
  tpose.torso = Quat(Eigen::AngleAxisd(0.7, Vec3::UnitY()));  // facing some heading
  const puppet_sample t = truth.sample(tpose, 0);
  for (int i = 0; i < kPotCount; ++i) r.tpose_raw[i] = t.pots[i];
  r.tpose_sensor = sample_quaternion(t);
  for (int j = 0; j < kPotCount; ++j) {
    PuppetPose turned = tpose;
    puppet_angle(turned, j) = 90;
    const puppet_sample s = truth.sample(turned, 0);
    for (int i = 0; i < kPotCount; ++i) r.turned_raw[j][i] = s.pots[i];
  }
  return r;
}

TEST(Calibration, ComputedFromReadingsGivesBackTheTruth) {
  const Calibration truth = test::test_calibration();
  const CalibrationResult result = compute_calibration(readings_for(truth));
  for (int i = 0; i < kPotCount; ++i) {
    const auto& got = result.calibration.pots[i];
    const auto& want = truth.pots[i];
    EXPECT_NEAR(got.offset_raw, want.offset_raw, 0.5) << i;
    EXPECT_EQ(got.sign, want.sign) << i;
    EXPECT_NEAR(got.gain_deg_per_count / want.gain_deg_per_count, 1.0, 2e-4) << i;
  }
  // The sensor's tilt is undone; the heading the puppet faced is kept.
  EXPECT_LT(result.calibration.orientation_offset.angularDistance(truth.orientation_offset), 1e-3);
  // Reversed pots (sign -1) are pointed out, nothing else.
  int reversed = 0;
  for (const auto& w : result.warnings) reversed += w.find("mounted reversed") != std::string::npos ? 1 : 0;
  EXPECT_EQ(reversed, 5);  // pots 1, 4, 7, 10, 13
  EXPECT_EQ(result.warnings.size(), 5u);
}

TEST(Calibration, DeadSaturatedAndMixedUpPotsAreWarnedAbout) {
  Calibration truth = test::test_calibration();
  for (auto& p : truth.pots) p.sign = 1;
  CalibrationReadings r = readings_for(truth);
  r.turned_raw[2][2] = r.tpose_raw[2] + 20;           // l_shoulder_twist: wiring
  r.turned_raw[5][5] = PUPPET_POT_FULL_SCALE;          // r_shoulder_flex: hits the end stop
  r.turned_raw[8][8] = r.tpose_raw[8] + 3000;          // l_hip_flex turned ...
  r.turned_raw[8][9] = r.tpose_raw[9] + 6000;          // ... but l_hip_abd moved more
  const CalibrationResult result = compute_calibration(r);
  auto warned = [&](const std::string& pot, const std::string& what) {
    for (const auto& w : result.warnings) {
      if (w.rfind(pot + ":", 0) == 0 && w.find(what) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(warned("l_shoulder_twist", "did not move"));
  EXPECT_EQ(result.calibration.pots[2].gain_deg_per_count, kNominalGainDegPerCount);
  EXPECT_TRUE(warned("r_shoulder_flex", "saturated"));
  EXPECT_TRUE(warned("l_hip_flex", "l_hip_abd moved more"));
  EXPECT_EQ(result.warnings.size(), 3u);
}

}  // namespace
}  // namespace ps
