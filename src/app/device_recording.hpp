// Recording one take from a puppet, started and stopped by the caller instead of by
// Enter on a terminal (the Python module's Recorder, the Blender panel's record
// buttons): a device session (device/device_session.hpp) whose frames feed a
// Recorder (device/recorder.hpp) from the session's reader thread, as `record` and
// `query --device` do.
#pragma once

#include <memory>
#include <mutex>
#include <string>

#include "core/error.hpp"
#include "device/calibration.hpp"
#include "device/device_session.hpp"
#include "device/recorder.hpp"
#include "puppet/take_file.hpp"

namespace ps {

struct DeviceRecordingOptions {
  std::string port;
  Calibration calibration;  // default: nominal
  bool stage = false;       // hold the orientation upright
  bool automatic = false;   // start on motion, stop after a second of stillness
  double max_s = 600;       // stop anyway after this long
  double timeout_s = 10;    // to wait for the device's HELLO
};

struct DeviceRecordingStatus {
  DeviceStatus device;
  Recorder::State state = Recorder::State::waiting;
  int samples = 0;
  double seconds = 0;
};

class DeviceRecording {
 public:
  explicit DeviceRecording(DeviceRecordingOptions options);
  ~DeviceRecording();
  DeviceRecording(const DeviceRecording&) = delete;
  DeviceRecording& operator=(const DeviceRecording&) = delete;

  // Opens the port and waits for the puppet's HELLO (the CLI's io error after
  // timeout_s); then records at once, or, automatic, from the first move.
  Status start();
  // Waits up to timeout_s for an automatic recording to end; whether it did.
  bool wait(double timeout_s);
  // Ends the recording and the session; the take recorded (too short a take is
  // validate_take's bad_input error).
  Expected<Take> stop();
  DeviceRecordingStatus status() const;

 private:
  DeviceRecordingOptions options_;
  std::unique_ptr<DeviceSession> session_;
  mutable std::mutex mutex_;  // guards recorder_: frames come on the session's thread
  Recorder recorder_;
};

}  // namespace ps
