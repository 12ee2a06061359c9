#include "app/device_recording.hpp"

#include <chrono>
#include <thread>

namespace ps {

namespace {

RecorderOptions recorder_options(const DeviceRecordingOptions& o) {
  RecorderOptions options;
  options.automatic = o.automatic;
  options.stage = o.stage;
  options.max_s = o.max_s;
  return options;
}

}  // namespace

DeviceRecording::DeviceRecording(DeviceRecordingOptions options)
    : options_(std::move(options)), recorder_(recorder_options(options_)) {}

DeviceRecording::~DeviceRecording() {
  if (session_) session_->stop();
}

Status DeviceRecording::start() {
  if (session_) return make_error(ErrorKind::usage, "the recording has already started");
  session_ = std::make_unique<DeviceSession>(SessionOptions{.port = options_.port, .calibration = options_.calibration});
  session_->subscribe([this](const DeviceFrame& frame) {
    std::lock_guard lock(mutex_);
    recorder_.add(frame);
  });
  session_->start();
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(options_.timeout_s);
  while (std::chrono::steady_clock::now() < until) {
    const DeviceStatus s = session_->status();
    if (s.state == DeviceState::connected && s.hello) {
      std::lock_guard lock(mutex_);
      if (!options_.automatic) recorder_.start();
      return ok();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const std::string last = session_->status().message;
  session_->stop();
  // The words of the command line's (cli/device_live.cpp).
  return make_error(ErrorKind::io,
                    "{}: no HELLO from a puppet within {} s (last status: {}); is it the puppet's "
                    "port, and is its firmware running?",
                    options_.port, options_.timeout_s, last);
}

bool DeviceRecording::wait(double timeout_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (true) {
    {
      std::lock_guard lock(mutex_);
      if (recorder_.state() == Recorder::State::done) return true;
    }
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

Expected<Take> DeviceRecording::stop() {
  if (!session_) return make_error(ErrorKind::usage, "the recording has not started");
  {
    std::lock_guard lock(mutex_);
    recorder_.stop();
  }
  session_->stop();  // joins the reader thread: no frame comes after this
  std::lock_guard lock(mutex_);
  return recorder_.take();
}

DeviceRecordingStatus DeviceRecording::status() const {
  DeviceRecordingStatus s;
  if (session_) s.device = session_->status();
  std::lock_guard lock(mutex_);
  s.state = recorder_.state();
  s.samples = recorder_.samples();
  s.seconds = recorder_.seconds();
  return s;
}

}  // namespace ps
