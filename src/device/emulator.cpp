// The emulated puppet on a pseudo-terminal (see emulator.hpp).
#include "device/emulator.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <thread>

#include "device/frame_decoder.hpp"
#include "puppet/retarget.hpp"

namespace ps {

namespace {

using Clock = std::chrono::steady_clock;

Error pty_error(const char* what) {
  return make_error(ErrorKind::io, "emulator: {}: {}", what, std::strerror(errno));
}

}  // namespace

PuppetPose take_pose_at(const Take& take, double t) {
  const auto& times = take.times_s;
  const double at = times.front() + std::max(t, 0.0);
  if (at >= times.back()) return take.poses.back();
  const auto next = std::upper_bound(times.begin(), times.end(), at);
  const auto k = static_cast<std::size_t>(next - times.begin());
  if (k == 0) return take.poses.front();
  const double u = (at - times[k - 1]) / (times[k] - times[k - 1]);
  return interpolate_pose(take.poses[k - 1], take.poses[k], u);
}

Take calibration_performance(double hold_s, double move_s, double turn_deg) {
  Take take;
  constexpr double kRate = 60.0;
  double t = 0;
  auto add = [&](const PuppetPose& pose) {
    take.times_s.push_back(t);
    take.poses.push_back(pose);
    t += 1.0 / kRate;
  };
  auto hold = [&](const PuppetPose& pose) {
    for (int k = 0; k < static_cast<int>(hold_s * kRate); ++k) add(pose);
  };
  auto move = [&](int pot, double from, double to) {
    const int steps = std::max(1, static_cast<int>(move_s * kRate));
    for (int k = 1; k <= steps; ++k) {
      const double u = static_cast<double>(k) / steps;
      PuppetPose pose;
      puppet_angle(pose, pot) = from + (to - from) * (3 * u * u - 2 * u * u * u);  // smoothstep
      add(pose);
    }
  };
  hold(PuppetPose{});
  for (int pot = 0; pot < kPuppetAngleCount; ++pot) {
    move(pot, 0, turn_deg);
    PuppetPose turned;
    puppet_angle(turned, pot) = turn_deg;
    hold(turned);
    move(pot, turn_deg, 0);
    hold(PuppetPose{});
  }
  take.source = "calibration performance";
  return take;
}

Emulator::Emulator(EmulatorOptions options)
    : options_(std::move(options)), random_(options_.seed), rate_hz_(options_.rate_hz) {
  streaming_ = options_.stream_at_start;
}

Expected<std::unique_ptr<Emulator>> Emulator::create(EmulatorOptions options) {
  if (auto valid = validate_take(options.take); !valid) return valid.take_error();
  if (auto valid = options.calibration.validate(); !valid) return valid.take_error();
  if (options.rate_hz < 1 || options.rate_hz > PUPPET_MAX_RATE_HZ) {
    return make_error(ErrorKind::usage, "rate must be 1..{} Hz", PUPPET_MAX_RATE_HZ);
  }
  for (const double rate :
       {options.garbage_rate, options.corrupt_rate, options.drop_rate, options.over_scale_rate}) {
    if (!(rate >= 0 && rate <= 1)) return make_error(ErrorKind::usage, "fault rates are chances per frame, 0..1");
  }
  if (!(options.speed > 0) || !(options.lead_in_s >= 0) || !(options.disconnect_after_s >= 0)) {
    return make_error(ErrorKind::usage, "speed must be > 0 and times >= 0");
  }
  std::unique_ptr<Emulator> emulator(new Emulator(std::move(options)));
  if (auto opened = emulator->open_pty(); !opened) return opened.take_error();
  return emulator;
}

Emulator::~Emulator() {
  close_pty();
  if (!options_.link.empty()) {
    std::error_code ec;
    std::filesystem::remove(options_.link, ec);
  }
}

EmulatorStats Emulator::stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

Status Emulator::open_pty() {
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_ < 0) return pty_error("posix_openpt");
  if (::grantpt(master_) != 0 || ::unlockpt(master_) != 0) return pty_error("grantpt/unlockpt");
  char name[128] = {};
  if (::ptsname_r(master_, name, sizeof name) != 0) return pty_error("ptsname");
  slave_path_ = name;
  // Holding the slave open keeps the master readable while no host is attached; raw
  // mode so that nothing is echoed back before the host configures it.
  slave_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave_ < 0) return pty_error("open the pty's slave side");
  termios tio{};
  if (::tcgetattr(slave_, &tio) == 0) {
    ::cfmakeraw(&tio);
    ::tcsetattr(slave_, TCSANOW, &tio);
  }
  ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
  if (!options_.link.empty()) {
    const std::string temporary = options_.link + ".new";
    ::unlink(temporary.c_str());
    if (::symlink(slave_path_.c_str(), temporary.c_str()) != 0 ||
        ::rename(temporary.c_str(), options_.link.c_str()) != 0) {
      return pty_error(("link " + options_.link).c_str());
    }
  }
  // A board's reset: bootloader chatter, then a delimiter and the HELLO.
  static constexpr char kBoot[] = "\r\nstk500v2 bootloader\r\n\x1b\x7f garbage";
  send(Frame(kBoot, kBoot + sizeof kBoot - 1));
  // The board restarts: its numbers, its clock and the performance start again.
  sequence_ = 0;
  device_time_us_ = 0;
  played_ = 0;
  streaming_ = options_.stream_at_start;
  send(Frame{0});
  send_hello();
  return ok();
}

void Emulator::close_pty() {
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
  slave_ = master_ = -1;
}

void Emulator::send(const Frame& frame) {
  std::size_t done = 0;
  int tries = 0;
  while (done < frame.size() && master_ >= 0) {
    const ssize_t put = ::write(master_, frame.data() + done, frame.size() - done);
    if (put > 0) {
      done += static_cast<std::size_t>(put);
    } else if (++tries > 3 || (errno != EAGAIN && errno != EINTR)) {
      return;  // nobody reads: the bytes are lost, as on a real link
    }
  }
}

void Emulator::send_hello() {
  puppet_hello h{};
  h.protocol_version = PUPPET_PROTOCOL_VERSION;
  h.firmware_version[0] = 1;
  h.device_id = options_.device_id;
  h.pot_count = PUPPET_POT_COUNT;
  h.rate_hz = rate_hz_;
  h.flags = static_cast<std::uint8_t>((options_.imu ? PUPPET_FLAG_IMU_PRESENT : 0u) |
                                      (streaming_ ? PUPPET_FLAG_STREAMING : 0u));
  std::snprintf(h.name, sizeof h.name, "%.15s", options_.name.c_str());
  send(encode_hello(sequence_++, h));
}

void Emulator::handle(const DevicePacket& command, const std::function<void(const std::string&)>& log) {
  std::uint8_t status = PUPPET_ACK_OK;
  switch (command.type) {
    case PUPPET_CMD_START: streaming_ = true; break;
    case PUPPET_CMD_STOP: streaming_ = false; break;
    case PUPPET_CMD_IDENTIFY: break;
    case PUPPET_CMD_SET_RATE: {
      const auto rate = command.rate_hz().value_or(0);
      if (rate < 1 || rate > PUPPET_MAX_RATE_HZ) {
        status = PUPPET_ACK_BAD_ARGUMENT;
      } else {
        rate_hz_ = rate;
      }
      break;
    }
    default: status = PUPPET_ACK_UNKNOWN_COMMAND; break;
  }
  {
    std::lock_guard lock(stats_mutex_);
    ++stats_.commands;
  }
  if (log) log(fmt::format("command {} #{} -> status {}", packet_type_name(command.type), command.sequence, status));
  send(encode_ack(command.sequence, command.type, status));
  if (command.type == PUPPET_CMD_IDENTIFY) send_hello();
}

Status Emulator::run(const std::atomic<bool>& stop, const std::function<void(const std::string&)>& log) {
  if (log) log(fmt::format("emulated puppet on {}", slave_path_));
  FrameDecoder commands;
  std::uniform_real_distribution<double> chance(0.0, 1.0);
  const auto started = Clock::now();
  auto next = started;
  bool disconnected = false;
  const double duration = options_.take.times_s.back() - options_.take.times_s.front();
  std::array<std::uint8_t, 512> buffer{};
  while (!stop) {
    const auto now = Clock::now();
    if (options_.disconnect_after_s > 0 && !disconnected &&
        now - started >= std::chrono::duration<double>(options_.disconnect_after_s)) {
      disconnected = true;
      close_pty();
      if (!options_.link.empty()) ::unlink(options_.link.c_str());
      {
        std::lock_guard lock(stats_mutex_);
        ++stats_.disconnects;
      }
      if (log) log("disconnected (the pty is gone)");
      const auto back = Clock::now() + std::chrono::duration<double>(options_.reconnect_after_s);
      while (!stop && Clock::now() < back) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (stop) break;
      if (auto opened = open_pty(); !opened) return opened;
      commands.reset();
      if (log) log(fmt::format("reconnected on {}", slave_path_));
      next = Clock::now();
      continue;
    }
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next - now);
    pollfd p{master_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::clamp<long long>(wait.count(), 0, 50)));
    if (ready > 0 && (p.revents & POLLIN) != 0) {
      const ssize_t got = ::read(master_, buffer.data(), buffer.size());
      if (got > 0) {
        commands.feed(std::span(buffer.data(), static_cast<std::size_t>(got)),
                      [&](const DevicePacket& packet) { handle(packet, log); });
      }
    }
    if (Clock::now() < next) continue;
    next += std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / (rate_hz_ * options_.speed)));
    if (Clock::now() - next > std::chrono::milliseconds(200)) next = Clock::now();  // fell far behind
    if (!streaming_) continue;
    double t = static_cast<double>(played_) / rate_hz_ - options_.lead_in_s;
    if (options_.loop && duration > 0 && t > 0) t = std::fmod(t, duration);
    puppet_sample sample = options_.calibration.sample(take_pose_at(options_.take, t), device_time_us_);
    if (!options_.imu) {
      sample.flags = static_cast<std::uint8_t>(sample.flags & ~PUPPET_FLAG_IMU_PRESENT);
      std::fill(std::begin(sample.quat), std::end(sample.quat), std::int16_t{0});
    }
    ++played_;
    device_time_us_ += static_cast<std::uint32_t>(1000000u / rate_hz_);
    const std::uint16_t sequence = sequence_++;
    std::lock_guard lock(stats_mutex_);
    ++stats_.frames;
    if (chance(random_) < options_.drop_rate) {
      ++stats_.dropped;
      continue;
    }
    bool spoiled = false;
    if (chance(random_) < options_.garbage_rate) {
      Frame garbage(1 + random_() % 16);
      for (auto& byte : garbage) byte = static_cast<std::uint8_t>(random_());
      if (random_() % 2 == 0) garbage.push_back(0);  // half the bursts end in a delimiter
      spoiled = garbage.back() != 0;
      ++stats_.garbage_bursts;
      send(garbage);
    }
    if (chance(random_) < options_.over_scale_rate) {
      auto& pot = sample.pots[random_() % PUPPET_POT_COUNT];
      pot = static_cast<std::uint16_t>(PUPPET_POT_FULL_SCALE + 1 + random_() % (65535 - PUPPET_POT_FULL_SCALE));
      ++stats_.over_scale;
    }
    Frame frame = encode_sample(sequence, sample);
    if (chance(random_) < options_.corrupt_rate) {
      auto& byte = frame[random_() % (frame.size() - 1)];
      byte = static_cast<std::uint8_t>(1 + (byte + random_() % 254) % 255);  // never 0, never itself
      spoiled = true;
    }
    if (spoiled) ++stats_.spoiled;
    send(frame);
  }
  return ok();
}

}  // namespace ps
