// A stand-in puppet on a pseudo-terminal: it answers the host's commands per the
// protocol (HELLO on IDENTIFY, ACK on every command, START/STOP/SET_RATE) and, while
// streaming, sends a take as raw device frames in real time, its angles turned back
// into pot readings through a calibration. Faults on request: bursts of garbage
// bytes, corrupted frames, dropped frames (their sequence numbers skipped), pots
// reading above full scale in frames that are otherwise sound, and a
// disconnect after which the pty disappears and a new one takes its place (behind
// the same symlink, like a board that is unplugged and plugged in again).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <random>
#include <string>

#include "core/error.hpp"
#include "device/calibration.hpp"
#include "device/packets.hpp"
#include "puppet/take_file.hpp"

namespace ps {

struct EmulatorOptions {
  Take take;                        // what the puppet performs
  Calibration calibration;          // inverted to make pot readings
  std::uint16_t rate_hz = PUPPET_DEFAULT_RATE_HZ;
  bool stream_at_start = false;     // stream before any START, as a board might
  bool loop = false;                // play the take again and again; else hold its last pose
  double lead_in_s = 0;             // hold the first pose this long before playing
  double speed = 1;                 // real-time factor (device times stay nominal)
  double garbage_rate = 0;          // chance per frame of a garbage burst before it
  double corrupt_rate = 0;          // chance per frame of one byte of it changed
  double drop_rate = 0;             // chance per frame that it is not sent
  double over_scale_rate = 0;       // chance per frame of one pot above full scale (sound CRC)
  double disconnect_after_s = 0;    // 0: never; else vanish after this long, once
  double reconnect_after_s = 0.5;   // how long it stays away
  std::string link;                 // symlink kept pointing at the current pty
  bool imu = true;                  // report an orientation sensor
  std::uint32_t seed = 1;
  std::uint32_t device_id = 0x50505401;
  std::string name = "emulated puppet";
};

struct EmulatorStats {
  std::uint64_t frames = 0;          // samples generated (sent or dropped)
  std::uint64_t dropped = 0;         // samples not sent (fault injection)
  std::uint64_t spoiled = 0;         // samples sent corrupted or after unterminated garbage
  std::uint64_t over_scale = 0;      // samples sent, well formed, with a pot above full scale
  std::uint64_t garbage_bursts = 0;
  std::uint64_t commands = 0;
  int disconnects = 0;
};

// The take's pose at time t (seconds from its first sample), clamped to its ends;
// the emulator plays frame k at t = k / rate (after the lead-in).
PuppetPose take_pose_at(const Take& take, double t);

class Emulator {
 public:
  static Expected<std::unique_ptr<Emulator>> create(EmulatorOptions options);
  ~Emulator();
  Emulator(const Emulator&) = delete;
  Emulator& operator=(const Emulator&) = delete;

  const std::string& slave_path() const { return slave_path_; }

  // Runs until `stop` is set. `log` gets one line per event (pty created, commands,
  // disconnects); it may be empty.
  Status run(const std::atomic<bool>& stop, const std::function<void(const std::string&)>& log = {});

  EmulatorStats stats() const;

 private:
  explicit Emulator(EmulatorOptions options);
  Status open_pty();
  void close_pty();
  void send(const Frame& frame);
  void handle(const DevicePacket& command, const std::function<void(const std::string&)>& log);
  void send_hello();

  EmulatorOptions options_;
  int master_ = -1, slave_ = -1;
  std::string slave_path_;
  std::mt19937 random_;
  std::uint16_t sequence_ = 0;
  std::uint16_t rate_hz_;
  bool streaming_ = false;
  std::uint64_t played_ = 0;       // frames played since the start of the stream
  std::uint32_t device_time_us_ = 0;
  mutable std::mutex stats_mutex_;
  EmulatorStats stats_;
};

// A scripted calibration performance: the T-pose held for hold_s, then for each pot in
// take-column order: turn the joint to +turn_deg over move_s, hold it hold_s, turn it
// back over move_s, hold hold_s. Torso upright throughout.
Take calibration_performance(double hold_s = 0.8, double move_s = 0.3, double turn_deg = 90.0);

}  // namespace ps
