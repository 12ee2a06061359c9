// The real firmware in simavr: the hello handshake, the sampling rate in simulated
// time, pot values against injected voltages, and the IMU's flags and quaternion.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "firmware/simulated_puppet.hpp"

namespace puppetsearch::firmware_test {
namespace {

constexpr double kPeriodUs = 1e6 / PUPPET_DEFAULT_RATE_HZ;

// Boots the firmware and returns the packets up to and including the first sample.
std::vector<Packet> boot(SimulatedPuppet& puppet) {
  EXPECT_TRUE(puppet.run_until_packet(PUPPET_SAMPLE, 1.0)) << "no sample within 1 s of reset";
  return puppet.take_packets();
}

// A sum of 16 conversions of `mv` against AVCC, as a real 10-bit ADC would give it;
// one code of quantisation per conversion either way.
void expect_pot(uint16_t sum, uint32_t mv, unsigned pot) {
  const double ideal = 16.0 * mv * 1023.0 / SimulatedPuppet::kAvccMillivolts;
  EXPECT_NEAR(sum, ideal, 16.0) << "pot " << pot << " at " << mv << " mV";
}

TEST(FirmwareBoot, HelloFirstThenSamplesAt60HzInSimulatedTime) {
  SimulatedPuppet puppet(PUPPET_FIRMWARE_ELF, true);
  auto packets = boot(puppet);
  ASSERT_GE(packets.size(), 2u);
  EXPECT_EQ(packets.front().type(), PUPPET_HELLO);
  EXPECT_EQ(packets.front().sequence(), 0u);
  auto hello = hellos_in(packets).at(0);
  EXPECT_EQ(hello.protocol_version, PUPPET_PROTOCOL_VERSION);
  EXPECT_EQ(hello.pot_count, PUPPET_POT_COUNT);
  EXPECT_EQ(hello.rate_hz, PUPPET_DEFAULT_RATE_HZ);
  EXPECT_EQ(hello.flags, PUPPET_FLAG_IMU_PRESENT | PUPPET_FLAG_STREAMING);
  EXPECT_EQ(std::string(hello.name, strnlen(hello.name, PUPPET_NAME_LENGTH)), "puppet-mega2560");
  EXPECT_LT(packets.front().time_s, 0.1) << "with an IMU the hello comes at once";

  puppet.reset_load_meter();
  puppet.run_for(1.0);
  auto more = puppet.take_packets();
  packets.insert(packets.end(), more.begin(), more.end());
  auto sample_packets = of_type(packets, PUPPET_SAMPLE);
  auto samples = samples_in(packets);
  ASSERT_GE(samples.size(), 59u);
  EXPECT_LE(samples.size(), 62u);
  for (size_t i = 1; i < samples.size(); ++i) {
    EXPECT_EQ(sample_packets[i].sequence(), static_cast<uint16_t>(sample_packets[i - 1].sequence() + 1));
    const double step_us = samples[i].time_us - samples[i - 1].time_us;
    EXPECT_NEAR(step_us, kPeriodUs, 30.0) << "sample " << i;
  }
  const size_t n = samples.size() - 1;
  // The mean period on the device clock, and on the simulator's clock by arrival.
  const double device_us = samples[n].time_us - samples[0].time_us;
  EXPECT_NEAR(device_us / static_cast<double>(n), kPeriodUs, 1.0);
  const double arrival_s = sample_packets[n].time_s - sample_packets[0].time_s;
  EXPECT_NEAR(arrival_s / static_cast<double>(n), 1.0 / 60.0, 20e-6);
  // The device's microseconds are the simulator's microseconds.
  EXPECT_NEAR(device_us, arrival_s * 1e6, 100.0);
  EXPECT_EQ(puppet.bad_frames(), 0);
  std::printf("60 Hz: mean period %.3f us on the device clock, %.3f us by arrival; awake %.1f%%\n",
              device_us / static_cast<double>(n), arrival_s * 1e6 / static_cast<double>(n),
              100.0 * puppet.awake_fraction());
}

TEST(FirmwareBoot, WithoutImuEveryFrameSaysSo) {
  SimulatedPuppet puppet(PUPPET_FIRMWARE_ELF, false);
  auto packets = boot(puppet);
  EXPECT_EQ(packets.front().type(), PUPPET_HELLO);
  EXPECT_EQ(hellos_in(packets).at(0).flags, PUPPET_FLAG_STREAMING);
  puppet.run_for(0.3);
  auto more = puppet.take_packets();
  packets.insert(packets.end(), more.begin(), more.end());
  auto samples = samples_in(packets);
  ASSERT_GE(samples.size(), 17u);
  for (const auto& s : samples) {
    EXPECT_EQ(s.flags & (PUPPET_FLAG_IMU_PRESENT | PUPPET_FLAG_IMU_ERROR), 0u);
    EXPECT_EQ(s.quat[0], 0);
  }
  EXPECT_EQ(puppet.bad_frames(), 0);
}

TEST(FirmwareSampling, PotsMatchInjectedVoltagesInSpecOrder) {
  SimulatedPuppet puppet(PUPPET_FIRMWARE_ELF, true);
  // Distinct voltages, so a swapped channel shows; pots 8..13 use the ADC's MUX5 half.
  std::array<uint32_t, PUPPET_POT_COUNT> mv{};
  for (unsigned i = 0; i < PUPPET_POT_COUNT; ++i) {
    mv[i] = 150 + 337 * i;
    puppet.set_pot_millivolts(i, mv[i]);
  }
  boot(puppet);
  puppet.run_for(0.1);
  auto samples = samples_in(puppet.take_packets());
  ASSERT_GE(samples.size(), 5u);
  for (const auto& s : samples) {
    for (unsigned i = 0; i < PUPPET_POT_COUNT; ++i) expect_pot(s.pots[i], mv[i], i);
    EXPECT_EQ(s.flags & PUPPET_FLAG_ADC_SATURATED, 0u);
  }

  // New voltages show from the next sample whose burst starts after the change.
  for (unsigned i = 0; i < PUPPET_POT_COUNT; ++i) {
    mv[i] = 4800 - 331 * i;
    puppet.set_pot_millivolts(i, mv[i]);
  }
  puppet.run_for(0.04);
  puppet.take_packets();
  puppet.run_for(0.1);
  samples = samples_in(puppet.take_packets());
  ASSERT_GE(samples.size(), 5u);
  for (const auto& s : samples) {
    for (unsigned i = 0; i < PUPPET_POT_COUNT; ++i) expect_pot(s.pots[i], mv[i], i);
  }
}

TEST(FirmwareSampling, PotAtEitherRailSetsSaturation) {
  SimulatedPuppet puppet(PUPPET_FIRMWARE_ELF, true);
  boot(puppet);
  for (uint32_t rail : {0u, SimulatedPuppet::kAvccMillivolts}) {
    puppet.set_pot_millivolts(11, rail);
    puppet.run_for(0.04);
    puppet.take_packets();
    puppet.run_for(0.05);
    auto samples = samples_in(puppet.take_packets());
    ASSERT_FALSE(samples.empty());
    for (const auto& s : samples) {
      EXPECT_NE(s.flags & PUPPET_FLAG_ADC_SATURATED, 0u) << rail << " mV";
      EXPECT_EQ(s.pots[11], rail == 0 ? 0u : PUPPET_POT_FULL_SCALE);
    }
  }
  puppet.set_pot_millivolts(11, 2500);
  puppet.run_for(0.04);
  puppet.take_packets();
  puppet.run_for(0.05);
  for (const auto& s : samples_in(puppet.take_packets())) {
    EXPECT_EQ(s.flags & PUPPET_FLAG_ADC_SATURATED, 0u);
  }
}

// The BNO055's quaternion (its world: +Z up) as the protocol carries it (the spec's
// world: +Y up): Rx(-90 deg) * q, in doubles.
std::array<double, 4> in_spec_world(const std::array<int16_t, 4>& q) {
  const double c = std::sqrt(0.5);
  return {c * (q[0] + q[1]), c * (q[1] - q[0]), c * (q[2] + q[3]), c * (q[3] - q[2])};
}

// Rotates v by the unit quaternion q (w, x, y, z).
std::array<double, 3> rotate(const std::array<double, 4>& q, const std::array<double, 3>& v) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return {(1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y - w * z) * v[1] + 2 * (x * z + w * y) * v[2],
          2 * (x * y + w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z - w * x) * v[2],
          2 * (x * z - w * y) * v[0] + 2 * (y * z + w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2]};
}

TEST(FirmwareImu, QuaternionPassesThroughInTheSpecsWorldFrame) {
  SimulatedPuppet puppet(PUPPET_FIRMWARE_ELF, true);
  // The sensor upright, turned 30 degrees about its world's vertical (+Z).
  const double half = 15.0 * M_PI / 180.0;
  const std::array<int16_t, 4> heading{static_cast<int16_t>(std::lround(16384 * std::cos(half))), 0, 0,
                                       static_cast<int16_t>(std::lround(16384 * std::sin(half)))};
  puppet.set_imu_quaternion(heading);
  boot(puppet);
  EXPECT_EQ(puppet.imu_mode(), 0x0C) << "the firmware puts the BNO055 in NDOF fusion mode";
  puppet.run_for(0.1);
  auto samples = samples_in(puppet.take_packets());
  ASSERT_GE(samples.size(), 5u);
  for (const auto& s : samples) {
    EXPECT_EQ(s.flags & (PUPPET_FLAG_IMU_PRESENT | PUPPET_FLAG_IMU_ERROR), PUPPET_FLAG_IMU_PRESENT);
    std::array<double, 4> q{};
    for (unsigned i = 0; i < 4; ++i) q[i] = s.quat[i] / PUPPET_QUAT_SCALE;
    // The sensor's up is the world's up (+Y) in the protocol's frame.
    auto up = rotate(q, {0, 0, 1});
    EXPECT_NEAR(up[0], 0, 1e-3);
    EXPECT_NEAR(up[1], 1, 1e-3);
    EXPECT_NEAR(up[2], 0, 1e-3);
  }

  // Any orientation: exactly the fixed frame change, to the count.
  const std::array<int16_t, 4> turned{-8192, 8192, -8192, 8192};
  const std::array<int16_t, 4> tilted{11585, -11585, 3, -7};
  for (const auto& raw : {turned, tilted}) {
    puppet.set_imu_quaternion(raw);
    puppet.run_for(0.02);
    puppet.take_packets();
    puppet.run_for(0.1);
    samples = samples_in(puppet.take_packets());
    ASSERT_GE(samples.size(), 5u);
    const auto expected = in_spec_world(raw);
    for (const auto& s : samples) {
      for (unsigned i = 0; i < 4; ++i) EXPECT_NEAR(s.quat[i], expected[i], 1.0) << "component " << i;
    }
  }
}

TEST(FirmwareImu, SensorThatStopsAnsweringGivesImuErrorAndSamplingGoesOn) {
  SimulatedPuppet puppet(PUPPET_FIRMWARE_ELF, true);
  const std::array<int16_t, 4> last{16000, 1000, -2000, 3000};
  puppet.set_imu_quaternion(last);
  boot(puppet);
  puppet.run_for(0.05);
  puppet.take_packets();

  puppet.set_imu_attached(false);
  puppet.run_for(0.02);
  puppet.take_packets();
  puppet.run_for(0.5);
  auto packets = puppet.take_packets();
  auto samples = samples_in(packets);
  ASSERT_GE(samples.size(), 29u) << "a missing sensor must not slow the sampling down";
  for (size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(samples[i].flags & (PUPPET_FLAG_IMU_PRESENT | PUPPET_FLAG_IMU_ERROR),
              PUPPET_FLAG_IMU_PRESENT | PUPPET_FLAG_IMU_ERROR);
    EXPECT_NEAR(samples[i].quat[1], in_spec_world(last)[1], 1.0) << "the stale value, flagged";
    if (i > 0) {
      EXPECT_NEAR(samples[i].time_us - samples[i - 1].time_us, kPeriodUs, 30.0);
    }
  }

  puppet.set_imu_attached(true);
  puppet.run_for(0.04);
  puppet.take_packets();
  puppet.run_for(0.1);
  for (const auto& s : samples_in(puppet.take_packets())) {
    EXPECT_EQ(s.flags & PUPPET_FLAG_IMU_ERROR, 0u);
  }
  EXPECT_EQ(puppet.bad_frames(), 0);
}

TEST(FirmwareImu, SensorThatHoldsTheBusCostsBoundedTimeAndGivesImuError) {
  SimulatedPuppet puppet(PUPPET_FIRMWARE_ELF, true);
  boot(puppet);
  puppet.set_imu_hangs_bus(true);
  puppet.run_for(0.02);
  puppet.take_packets();
  puppet.reset_load_meter();
  puppet.run_for(0.5);
  const double awake = puppet.awake_fraction();
  auto samples = samples_in(puppet.take_packets());
  ASSERT_GE(samples.size(), 29u) << "every bus wait is bounded, so sampling keeps its rate";
  for (size_t i = 0; i < samples.size(); ++i) {
    EXPECT_NE(samples[i].flags & PUPPET_FLAG_IMU_ERROR, 0u);
    if (i > 0) {
      EXPECT_NEAR(samples[i].time_us - samples[i - 1].time_us, kPeriodUs, 30.0);
    }
  }
  std::printf("hung bus: awake %.1f%%\n", 100.0 * awake);
  EXPECT_LT(awake, 0.5);

  puppet.set_imu_hangs_bus(false);
  puppet.run_for(0.04);
  puppet.take_packets();
  puppet.run_for(0.1);
  for (const auto& s : samples_in(puppet.take_packets())) {
    EXPECT_EQ(s.flags & PUPPET_FLAG_IMU_ERROR, 0u);
  }
}

TEST(FirmwareImu, SensorThatResetItselfIsPutBackIntoFusionMode) {
  SimulatedPuppet puppet(PUPPET_FIRMWARE_ELF, true);
  boot(puppet);
  puppet.set_imu_mode(0x00);  // a brown-out: the BNO055 is back in CONFIG mode
  puppet.run_for(0.1);
  auto samples = samples_in(puppet.take_packets());
  ASSERT_FALSE(samples.empty());
  EXPECT_NE(samples.back().flags & PUPPET_FLAG_IMU_ERROR, 0u) << "all-zero fusion data is invalid";
  puppet.run_for(1.2);  // the firmware asks for NDOF again after 64 bad samples
  EXPECT_EQ(puppet.imu_mode(), 0x0C);
  samples = samples_in(puppet.take_packets());
  ASSERT_FALSE(samples.empty());
  EXPECT_EQ(samples.back().flags & PUPPET_FLAG_IMU_ERROR, 0u);
}

}  // namespace
}  // namespace puppetsearch::firmware_test
