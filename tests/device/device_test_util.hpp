// Helpers for the device tests: hand-made samples and byte streams.
#pragma once

#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "device/calibration.hpp"
#include "device/emulator.hpp"
#include "device/frame_decoder.hpp"

namespace ps::test {

// A sample whose every field follows from n, so a test can tell which one it got.
inline puppet_sample numbered_sample(std::uint32_t n) {
  puppet_sample s{};
  s.time_us = n * 16667u;
  s.flags = PUPPET_FLAG_IMU_PRESENT;
  for (unsigned i = 0; i < PUPPET_POT_COUNT; ++i) {
    s.pots[i] = static_cast<std::uint16_t>((n * 37u + i * 1000u) % (PUPPET_POT_FULL_SCALE + 1));
  }
  s.quat[0] = 16384;
  s.quat[2] = static_cast<std::int16_t>(n % 200);
  return s;
}

inline void append(std::vector<std::uint8_t>& to, const std::vector<std::uint8_t>& bytes) {
  to.insert(to.end(), bytes.begin(), bytes.end());
}

inline std::vector<DevicePacket> decode_all(FrameDecoder& decoder, const std::vector<std::uint8_t>& bytes) {
  std::vector<DevicePacket> out;
  decoder.feed(bytes, [&](const DevicePacket& p) { out.push_back(p); });
  return out;
}

inline Calibration test_calibration() {
  Calibration c;
  for (int i = 0; i < kPotCount; ++i) {
    auto& p = c.pots[static_cast<std::size_t>(i)];
    p.offset_raw = 7000 + 150.0 * i;
    p.gain_deg_per_count = 360.0 / PUPPET_POT_FULL_SCALE * (1.0 + 0.01 * i);  // about +-180 degrees
    p.sign = (i % 3 == 1) ? -1 : 1;
  }
  c.orientation_offset = Quat(Eigen::AngleAxisd(0.2, Vec3(1, 0, 0.5).normalized()));  // a tilt, no yaw
  c.device_name = "test puppet";
  c.device_id = 7;
  return c;
}

inline std::string temp_link(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string(name) + std::to_string(::getpid()))).string();
}

// Runs an emulator on a thread for the life of the object.
struct RunningEmulator {
  std::unique_ptr<Emulator> emulator;
  std::atomic<bool> stop{false};
  std::thread thread;
  explicit RunningEmulator(EmulatorOptions options) {
    auto created = Emulator::create(std::move(options));
    EXPECT_TRUE(created) << created.error().describe();
    if (!created) return;
    emulator = std::move(*created);
    thread = std::thread([this] { (void)emulator->run(stop); });
  }
  ~RunningEmulator() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
};

}  // namespace ps::test
