// What the device commands (calibrate, record, query --device) share: a session whose
// frames land in a queue and whose status changes are printed, Enter on stdin, the
// one-line live readout, and recording one performance into a take.
#pragma once

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "device/device_session.hpp"
#include "device/recorder.hpp"

namespace ps::cli {

class LiveDevice {
 public:
  explicit LiveDevice(SessionOptions options);
  ~LiveDevice();
  // Starts the session and waits up to timeout_s for the device's HELLO.
  Expected<puppet_hello> connect(double timeout_s);
  // Frames that came since the last call (waits up to 50 ms for one).
  std::vector<DeviceFrame> frames();
  // Prints status changes that came since the last call (stderr).
  void print_status();
  DeviceSession& session() { return *session_; }

 private:
  std::string port_;
  std::unique_ptr<DeviceSession> session_;
  FrameQueue queue_;
  std::mutex mutex_;
  std::vector<std::string> messages_;
  bool live_line_ = false;
  DeviceState last_state_ = DeviceState::stopped;         // the reader thread's
  std::chrono::steady_clock::time_point last_counts_{};  // the reader thread's
  friend void live_line(LiveDevice& device, const std::string& text);
};

// Rewrites the live line on stderr when it is a terminal (nothing otherwise).
void live_line(LiveDevice& device, const std::string& text);

// Enter on stdin, without blocking; false forever once stdin is closed.
class EnterKey {
 public:
  bool pressed();
  bool closed() const { return closed_; }

 private:
  bool closed_ = false;
};

// The 14 angles, short names, for the live line.
std::string angles_text(const PuppetPose& pose);

struct RecordSettings {
  std::string device;
  std::string calib;
  bool stage = false;
  bool automatic = false;
  double max_seconds = 600;
  double timeout_s = 10;
};
void add_record_options(CLI::App& command, RecordSettings& settings);

// Connects, records one performance (Enter to start and stop, or automatically)
// and returns it as a take.
Expected<Take> record_performance(const RecordSettings& settings);

// Tells the user (stderr) when a take has gaps, and why if the session knows.
void warn_about_gaps(const Take& take, int reconnects);

}  // namespace ps::cli
