// The live device session's reader thread (see device_session.hpp).
#include "device/device_session.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "device/serial_port.hpp"

namespace ps {

namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr milliseconds kIdentifyEvery{500};  // until a HELLO answers
constexpr milliseconds kReadTimeout{50};     // how often the thread looks at running_
constexpr milliseconds kStatsEvery{250};     // status updates for changing counts

std::string describe(const puppet_hello& h) {
  return fmt::format("'{}' (id {}, firmware {}.{}.{}, protocol {}, {} Hz, {})", hello_name(h),
                     h.device_id, h.firmware_version[0], h.firmware_version[1], h.firmware_version[2],
                     h.protocol_version, h.rate_hz,
                     (h.flags & PUPPET_FLAG_IMU_PRESENT) != 0 ? "with orientation sensor"
                                                              : "no orientation sensor");
}

}  // namespace

const char* to_string(DeviceState state) {
  switch (state) {
    case DeviceState::connecting: return "connecting";
    case DeviceState::connected: return "connected";
    case DeviceState::disconnected: return "disconnected";
    case DeviceState::stopped: return "stopped";
  }
  return "?";
}

DeviceSession::DeviceSession(SessionOptions options) : options_(std::move(options)) {}

DeviceSession::~DeviceSession() { stop(); }

int DeviceSession::subscribe(FrameCallback callback) {
  std::lock_guard lock(callbacks_mutex_);
  frame_callbacks_.emplace_back(next_id_, std::move(callback));
  return next_id_++;
}

void DeviceSession::unsubscribe(int id) {
  std::lock_guard lock(callbacks_mutex_);
  std::erase_if(frame_callbacks_, [id](const auto& entry) { return entry.first == id; });
  std::erase_if(status_callbacks_, [id](const auto& entry) { return entry.first == id; });
}

int DeviceSession::on_status(StatusCallback callback) {
  std::lock_guard lock(callbacks_mutex_);
  status_callbacks_.emplace_back(next_id_, std::move(callback));
  return next_id_++;
}

void DeviceSession::start() {
  if (running_.exchange(true)) return;
  started_ = Clock::now();
  thread_ = std::thread([this] { run(); });
}

void DeviceSession::stop() {
  if (!running_.exchange(false)) return;
  if (thread_.joinable()) thread_.join();
}

void DeviceSession::send(std::uint8_t command, std::uint16_t rate_hz) {
  std::lock_guard lock(mutex_);
  outbox_.emplace_back(command, rate_hz);
}

std::uint64_t DeviceSession::out_of_range_count() const {
  std::lock_guard lock(mutex_);
  return status_.out_of_range;
}

DeviceStatus DeviceSession::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

void DeviceSession::publish(DeviceState state, std::string message) {
  DeviceStatus copy;
  {
    std::lock_guard lock(mutex_);
    status_.state = state;
    status_.message = std::move(message);
    status_.decoder = decoder_.stats();
    if (state != DeviceState::connected) status_.hello.reset();
    copy = status_;
  }
  std::lock_guard lock(callbacks_mutex_);
  for (const auto& [id, callback] : status_callbacks_) callback(copy);
}

void DeviceSession::sleep_for(milliseconds duration) const {
  const auto until = Clock::now() + duration;
  while (running_ && Clock::now() < until) std::this_thread::sleep_for(milliseconds(10));
}

void DeviceSession::on_packet(const DevicePacket& packet, Clock::time_point now) {
  if (const auto hello = packet.hello()) {
    const bool first = !trusted_;
    trusted_ = true;
    if (hello->protocol_version != PUPPET_PROTOCOL_VERSION || hello->pot_count != PUPPET_POT_COUNT) {
      trusted_ = false;
      publish(DeviceState::connecting,
              fmt::format("{}: the device speaks protocol {} with {} pots; this program needs "
                          "protocol {} with {} pots",
                          options_.port, hello->protocol_version, hello->pot_count,
                          PUPPET_PROTOCOL_VERSION, PUPPET_POT_COUNT));
      return;
    }
    {
      std::lock_guard lock(mutex_);
      status_.hello = *hello;
    }
    if (options_.rate_hz != 0 && hello->rate_hz != options_.rate_hz) {
      pending_.emplace_back(PUPPET_CMD_SET_RATE, options_.rate_hz);
    }
    if (options_.start_streaming && (hello->flags & PUPPET_FLAG_STREAMING) == 0) {
      pending_.emplace_back(PUPPET_CMD_START, 0);
    }
    if (first) {
      publish(DeviceState::connected,
              fmt::format("connected to {} on {}", describe(*hello), options_.port));
    }
    return;
  }
  if (const auto ack = packet.ack()) {
    if (ack->second != PUPPET_ACK_OK) {
      publish(trusted_ ? DeviceState::connected : DeviceState::connecting,
              fmt::format("the device refused {} (status {})", packet_type_name(ack->first), ack->second));
    }
    return;
  }
  const auto sample = packet.sample();
  if (!sample) return;  // a command echoed back, or a type for the host to ignore
  if (!trusted_) {
    std::lock_guard lock(mutex_);
    ++status_.untrusted;
    return;
  }
  if (std::any_of(std::begin(sample->pots), std::end(sample->pots),
                  [](std::uint16_t raw) { return raw > PUPPET_POT_FULL_SCALE; })) {
    std::lock_guard lock(mutex_);
    ++status_.out_of_range;
    return;
  }
  DeviceFrame frame;
  frame.host_time = now;
  frame.host_time_s = std::chrono::duration<double>(now - started_).count();
  frame.device_time_us = sample->time_us;
  frame.sequence = packet.sequence;
  frame.flags = sample->flags;
  frame.pose = options_.calibration.pose(*sample);
  frame.raw = *sample;
  {
    std::lock_guard lock(mutex_);
    ++status_.frames;
  }
  chunk_.push_back(frame);
}

void DeviceSession::deliver_chunk() {
  // Frames read together get the read's time less their device-clock distance to
  // the last of them, so that host times increase from frame to frame.
  if (chunk_.empty()) return;
  const std::uint32_t last_us = chunk_.back().device_time_us;
  for (DeviceFrame& f : chunk_) {
    const std::uint32_t behind_us = last_us - f.device_time_us;  // wraps like the clock
    if (behind_us < 1000000u) f.host_time -= std::chrono::microseconds(behind_us);
    // A backlog read at once must not reach back before the frames already delivered.
    f.host_time = std::max(f.host_time, last_host_time_);
    last_host_time_ = f.host_time;
    f.host_time_s = std::chrono::duration<double>(f.host_time - started_).count();
  }
  std::lock_guard lock(callbacks_mutex_);
  for (const DeviceFrame& f : chunk_) {
    for (const auto& [id, callback] : frame_callbacks_) callback(f);
  }
  chunk_.clear();
}

void DeviceSession::run() {
  milliseconds backoff = options_.min_backoff;
  bool opened_before = false;
  std::array<std::uint8_t, 4096> buffer{};
  while (running_) {
    publish(DeviceState::connecting, fmt::format("opening {}", options_.port));
    auto port = SerialPort::open(options_.port);
    if (!port) {
      publish(DeviceState::disconnected,
              fmt::format("{}; trying again in {} ms", port.error().message, backoff.count()));
      sleep_for(backoff);
      backoff = std::min(backoff * 2, options_.max_backoff);
      continue;
    }
    if (opened_before) {
      std::lock_guard lock(mutex_);
      ++status_.reconnects;
    }
    opened_before = true;
    decoder_.reset();
    trusted_ = false;
    pending_.clear();
    {
      std::lock_guard lock(mutex_);
      outbox_.clear();  // commands meant for the device that went away
    }
    auto command = [&](std::uint8_t type, std::uint16_t rate) {
      const Frame frame = encode_command(type, command_sequence_++, rate);
      return port->write(frame);
    };
    publish(DeviceState::connecting,
            fmt::format("{} is open; waiting for the device's HELLO", options_.port));
    Status alive = command(PUPPET_CMD_IDENTIFY, 0);
    auto last_identify = Clock::now();
    auto last_stats = Clock::now();
    DecoderStats reported = decoder_.stats();
    std::uint64_t reported_out_of_range = out_of_range_count();
    while (running_ && alive) {
      if (!trusted_ && Clock::now() - last_identify > kIdentifyEvery) {
        alive = command(PUPPET_CMD_IDENTIFY, 0);
        last_identify = Clock::now();
      }
      if (trusted_) {
        std::deque<std::pair<std::uint8_t, std::uint16_t>> out;
        {
          std::lock_guard lock(mutex_);
          out.swap(outbox_);
        }
        for (const auto& [type, rate] : out) {
          if (alive) alive = command(type, rate);
        }
      }
      if (!alive) break;
      auto got = port->read(buffer, kReadTimeout);
      if (!got) {
        alive = got.take_error();
        break;
      }
      const auto now = Clock::now();
      decoder_.feed(std::span(buffer.data(), *got),
                    [&](const DevicePacket& packet) { on_packet(packet, now); });
      deliver_chunk();
      for (const auto& [type, rate] : pending_) {
        if (alive) alive = command(type, rate);
      }
      pending_.clear();
      const DecoderStats& s = decoder_.stats();
      const std::uint64_t out_of_range = out_of_range_count();
      if ((s.dropped_frames != reported.dropped_frames || s.bad_frames != reported.bad_frames ||
           out_of_range != reported_out_of_range) &&
          now - last_stats > kStatsEvery) {
        reported = s;
        reported_out_of_range = out_of_range;
        last_stats = now;
        std::string counts = fmt::format("{} frames dropped, {} bad frames", s.dropped_frames, s.bad_frames);
        if (out_of_range != 0) {
          counts += fmt::format(", {} samples rejected with a pot above full scale ({})", out_of_range,
                                PUPPET_POT_FULL_SCALE);
        }
        publish(trusted_ ? DeviceState::connected : DeviceState::connecting, counts + " so far");
      }
    }
    if (!running_) {
      if (trusted_ && alive) (void)command(PUPPET_CMD_STOP, 0);
      break;
    }
    if (trusted_) backoff = options_.min_backoff;  // it worked until it went away
    publish(DeviceState::disconnected,
            fmt::format("{}; opening it again in {} ms", alive.error().message, backoff.count()));
    sleep_for(backoff);
    backoff = std::min(backoff * 2, options_.max_backoff);
  }
  publish(DeviceState::stopped, fmt::format("stopped reading {}", options_.port));
}

}  // namespace ps
