// A live session with a puppet on a serial port, for the command line and the web UI.
// A reader thread opens the port, waits for the device's HELLO (no sample before it is
// trusted: opening the port resets many boards and their bootloader prints garbage),
// sends START, and hands each calibrated frame to the subscribers. When the device
// goes away (unplugged, EIO/ENXIO) it closes the port and opens it again with
// back-off (100 ms doubling to 2 s), reporting each change of state.
//
//   DeviceSession session({.port = "/dev/ttyACM0", .calibration = calib});
//   session.on_status([](const DeviceStatus& s) { ... });   // before start()
//   session.subscribe([](const DeviceFrame& f) { ... });
//   session.start();  ...  session.stop();
//
// Callbacks run on the reader thread: keep them short, and do not call stop() or
// (un)subscribe from inside one.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "device/calibration.hpp"
#include "device/frame_decoder.hpp"

namespace ps {

// One calibrated sample.
struct DeviceFrame {
  // When it was read, less its device-clock distance to the last frame of the same read
  // (never before the frame delivered before it).
  std::chrono::steady_clock::time_point host_time;
  double host_time_s = 0;                           // the same, seconds since start()
  std::uint32_t device_time_us = 0;
  std::uint16_t sequence = 0;
  std::uint8_t flags = 0;  // PUPPET_FLAG_*
  PuppetPose pose;         // 14 angles (degrees, take-column order) and torso quaternion
  puppet_sample raw{};     // what the device sent
};

enum class DeviceState { connecting, connected, disconnected, stopped };
const char* to_string(DeviceState state);

struct DeviceStatus {
  DeviceState state = DeviceState::stopped;
  std::string message;                // for people: "connected to puppet (id 1, firmware 1.0.0) ..."
  std::optional<puppet_hello> hello;  // the last HELLO, while connected
  DecoderStats decoder;               // over the whole session, across reconnects
  std::uint64_t frames = 0;           // delivered to subscribers
  std::uint64_t untrusted = 0;        // samples ignored because no HELLO came first
  // Samples rejected because a pot read above PUPPET_POT_FULL_SCALE: no sound firmware
  // sends one (16 10-bit conversions), so such a frame passed its CRC yet is not a pose.
  std::uint64_t out_of_range = 0;
  int reconnects = 0;                 // times the port was opened again after a loss
};

struct SessionOptions {
  std::string port;                  // e.g. /dev/ttyACM0, or the emulator's --link path
  Calibration calibration;           // default: nominal (mid-scale offsets)
  bool start_streaming = true;       // send START after each HELLO
  std::uint16_t rate_hz = 0;         // send SET_RATE after each HELLO; 0 = the device's rate
  std::chrono::milliseconds min_backoff{100}, max_backoff{2000};
};

class DeviceSession {
 public:
  using FrameCallback = std::function<void(const DeviceFrame&)>;
  using StatusCallback = std::function<void(const DeviceStatus&)>;

  explicit DeviceSession(SessionOptions options);
  ~DeviceSession();  // stop()
  DeviceSession(const DeviceSession&) = delete;
  DeviceSession& operator=(const DeviceSession&) = delete;

  int subscribe(FrameCallback callback);  // returns an id for unsubscribe
  void unsubscribe(int id);
  int on_status(StatusCallback callback);  // called on every change of state and of counts

  void start();  // starts the reader thread
  void stop();   // sends STOP if connected, joins the thread

  // Queues a command (PUPPET_CMD_*): sent once the device has said HELLO; dropped if the
  // port is lost before.
  void send(std::uint8_t command, std::uint16_t rate_hz = 0);

  DeviceStatus status() const;

 private:
  void run();
  void publish(DeviceState state, std::string message);
  void on_packet(const DevicePacket& packet, std::chrono::steady_clock::time_point now);
  void sleep_for(std::chrono::milliseconds duration) const;
  void deliver_chunk();
  std::uint64_t out_of_range_count() const;

  SessionOptions options_;
  std::atomic<bool> running_{false};
  std::thread thread_;
  std::mutex callbacks_mutex_;  // held while calling back, so unsubscribe is final
  std::vector<std::pair<int, FrameCallback>> frame_callbacks_;
  std::vector<std::pair<int, StatusCallback>> status_callbacks_;
  int next_id_ = 1;
  mutable std::mutex mutex_;  // guards status_ and outbox_
  DeviceStatus status_;
  std::deque<std::pair<std::uint8_t, std::uint16_t>> outbox_;
  // Reader-thread state.
  FrameDecoder decoder_;
  bool trusted_ = false;
  std::uint16_t command_sequence_ = 0;
  std::chrono::steady_clock::time_point started_;
  std::vector<std::pair<std::uint8_t, std::uint16_t>> pending_;  // to send after a HELLO
  std::vector<DeviceFrame> chunk_;  // decoded from one read, delivered together
  std::chrono::steady_clock::time_point last_host_time_{};  // of the last frame delivered
};

}  // namespace ps
