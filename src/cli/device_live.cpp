// The device commands' shared pieces (see device_live.hpp).
#include "cli/device_live.hpp"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <thread>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.hpp"

namespace ps::cli {

LiveDevice::LiveDevice(SessionOptions options)
    : port_(options.port), session_(std::make_unique<DeviceSession>(std::move(options))) {
  session_->subscribe([this](const DeviceFrame& f) { queue_.push(f); });
  session_->on_status([this](const DeviceStatus& s) {
    // Count updates come every 250 ms while frames are lost: print one in 5 s.
    const auto now = std::chrono::steady_clock::now();
    const bool counts_only = s.state == last_state_ && s.message.find("frames dropped") != std::string::npos;
    if (counts_only && now - last_counts_ < std::chrono::seconds(5)) return;
    if (counts_only) last_counts_ = now;
    last_state_ = s.state;
    std::lock_guard lock(mutex_);
    messages_.push_back(fmt::format("{}: {}", to_string(s.state), s.message));
  });
}

LiveDevice::~LiveDevice() {
  session_->stop();
  if (live_line_) std::fputs("\n", stderr);
}

void LiveDevice::print_status() {
  std::vector<std::string> lines;
  {
    std::lock_guard lock(mutex_);
    lines.swap(messages_);
  }
  for (const auto& line : lines) {
    std::fprintf(stderr, "%s%s\n", live_line_ ? "\r\033[K" : "", line.c_str());
  }
}

Expected<puppet_hello> LiveDevice::connect(double timeout_s) {
  session_->start();
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < until) {
    print_status();
    const DeviceStatus s = session_->status();
    if (s.state == DeviceState::connected && s.hello) return *s.hello;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  print_status();
  return make_error(ErrorKind::io,
                    "{}: no HELLO from a puppet within {} s (last status: {}); is it the puppet's "
                    "port, and is its firmware running?",
                    port_, timeout_s,
                    session_->status().message);
}

std::vector<DeviceFrame> LiveDevice::frames() { return queue_.pop(std::chrono::milliseconds(50)); }

void live_line(LiveDevice& device, const std::string& text) {
  if (::isatty(2) == 0) return;
  device.live_line_ = true;
  std::fprintf(stderr, "\r\033[K%s", text.c_str());
  std::fflush(stderr);
}

bool EnterKey::pressed() {
  if (closed_) return false;
  pollfd p{0, POLLIN, 0};
  if (::poll(&p, 1, 0) <= 0) return false;
  char buffer[256];
  const ssize_t got = ::read(0, buffer, sizeof buffer);
  if (got <= 0) {
    closed_ = true;
    return false;
  }
  for (ssize_t i = 0; i < got; ++i) {
    if (buffer[i] == '\n') return true;
  }
  return false;
}

std::string angles_text(const PuppetPose& pose) {
  static constexpr const char* kShort[] = {"lsa", "lsf", "lst", "lel", "rsa", "rsf", "rst",
                                           "rel", "lhf", "lha", "lkn", "rhf", "rha", "rkn"};
  std::string text;
  for (int i = 0; i < kPuppetAngleCount; ++i) text += fmt::format(" {} {:4.0f}", kShort[i], puppet_angle(pose, i));
  return text;
}

void add_record_options(CLI::App& command, RecordSettings& s) {
  command.add_option("--device", s.device, "the puppet's serial port, e.g. /dev/ttyACM0 (or an emulator's pty)")
      ->required();
  command.add_option("--calib", s.calib, "calibration file written by `puppetsearch calibrate`")->required();
  command.add_flag("--stage", s.stage, "the puppet is fixed to a stage: hold the orientation upright");
  command.add_flag("--auto", s.automatic,
                   "start when the puppet moves, stop after about a second of stillness "
                   "(default: press Enter to start and to stop)");
  command.add_option("--max-seconds", s.max_seconds, "stop recording after this long")
      ->capture_default_str()->check(CLI::PositiveNumber);
  command.add_option("--timeout", s.timeout_s, "seconds to wait for the device's HELLO")
      ->capture_default_str()->check(CLI::PositiveNumber);
}

Expected<Take> record_performance(const RecordSettings& s) {
  auto calibration = read_calibration(resolve_input(s.calib));
  if (!calibration) return calibration.take_error();
  LiveDevice device({.port = s.device, .calibration = *calibration});
  auto hello = device.connect(s.timeout_s);
  if (!hello) return hello.take_error();
  RecorderOptions options;
  options.automatic = s.automatic;
  options.stage = s.stage;
  options.max_s = s.max_seconds;
  Recorder recorder(options);
  EnterKey enter;
  std::fprintf(stderr, "%s\n",
               s.automatic ? "move the puppet to start; recording stops after a second of stillness"
                           : "press Enter to start recording");
  auto last_line = std::chrono::steady_clock::now();
  auto last_frame = std::chrono::steady_clock::now();
  while (recorder.state() != Recorder::State::done) {
    const auto frames = device.frames();
    if (!frames.empty()) last_frame = std::chrono::steady_clock::now();
    if (recorder.state() == Recorder::State::recording &&
        std::chrono::steady_clock::now() - last_frame > std::chrono::seconds(5)) {
      std::fprintf(stderr, "no frames for 5 s: stopping the recording\n");
      recorder.stop();
    }
    for (const DeviceFrame& f : frames) {
      const auto before = recorder.state();
      recorder.add(f);
      if (before == Recorder::State::waiting && recorder.state() == Recorder::State::recording) {
        std::fprintf(stderr, "%srecording%s\n", ::isatty(2) != 0 ? "\r\033[K" : "",
                     s.automatic ? "" : "; press Enter to stop");
      }
      if (f.host_time - last_line > std::chrono::milliseconds(100)) {
        last_line = f.host_time;
        live_line(device, fmt::format("{} {:5.1f} s |{}",
                                      recorder.state() == Recorder::State::recording ? "REC" : "   ",
                                      recorder.seconds(), angles_text(f.pose)));
      }
    }
    device.print_status();
    if (enter.pressed()) {
      if (recorder.state() == Recorder::State::waiting) {
        recorder.start();
        std::fprintf(stderr, "%srecording; press Enter to stop\n", ::isatty(2) != 0 ? "\r\033[K" : "");
      } else {
        recorder.stop();
      }
    }
    if (enter.closed() && !s.automatic) {
      return make_error(ErrorKind::usage,
                        "stdin was closed before Enter was pressed; use --auto to start and stop by motion");
    }
  }
  const DeviceStatus status = device.session().status();
  std::fprintf(stderr, "%srecorded %d samples (%.2f s); %llu frames dropped, %llu bad frames\n",
               ::isatty(2) != 0 ? "\r\033[K" : "", recorder.samples(), recorder.seconds(),
               static_cast<unsigned long long>(status.decoder.dropped_frames),
               static_cast<unsigned long long>(status.decoder.bad_frames));
  if (status.out_of_range != 0) {
    std::fprintf(stderr, "warning: %llu samples rejected: a pot read above full scale (%u); check the wiring\n",
                 static_cast<unsigned long long>(status.out_of_range), PUPPET_POT_FULL_SCALE);
  }
  auto take = recorder.take();
  if (take) warn_about_gaps(*take, status.reconnects);
  return take;
}

void warn_about_gaps(const Take& take, int reconnects) {
  if (take.gaps.empty()) return;
  const TakeGap longest = *std::max_element(take.gaps.begin(), take.gaps.end(), [](const TakeGap& a, const TakeGap& b) {
    return a.to_s - a.from_s < b.to_s - b.from_s;
  });
  std::string causes = reconnects > 0 ? fmt::format("the device was disconnected {} time{}", reconnects,
                                                    reconnects == 1 ? "" : "s")
                                      : std::string("frames were lost");
  std::fprintf(stderr,
               "warning: the take has %zu gap%s without samples (the longest %.2f s, at %.2f s; %s); "
               "they are marked with '# gap' lines in the take file\n",
               take.gaps.size(), take.gaps.size() == 1 ? "" : "s", longest.to_s - longest.from_s, longest.from_s,
               causes.c_str());
}

}  // namespace ps::cli
