// Live puppet frames: the one interface through which every live source reaches the
// web UI. A source pushes frames (the 14 pot angles and the torso quaternion, with
// the host time they arrived); the page's stream and the live queries read them.
// Sources: the virtual puppet (frames posted by the page), a take played back
// (TakePlayer), and the device session (its subscriber pushes here).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/error.hpp"
#include "puppet/puppet_model.hpp"
#include "puppet/take_file.hpp"

namespace ps::server {

// Seconds on the host's steady clock, the time base of every live frame.
double host_now_s();

struct PuppetFrame {
  std::uint64_t seq = 0;     // assigned by LiveHub::push, 1, 2, ...
  double host_time_s = 0;    // host_now_s() when the frame arrived
  std::string source;        // "virtual", "take", "device"
  PuppetPose pose;
};

// Keeps the last kHistorySeconds of frames; thread-safe.
class LiveHub {
 public:
  static constexpr double kHistorySeconds = 120.0;

  // Stores the frame with the next sequence number. Frames whose time is not after
  // the previous frame's are moved just after it, so times stay strictly increasing
  // (take files require that). Returns the sequence number.
  std::uint64_t push(PuppetFrame frame);

  // Frames with seq > after_seq, waiting up to `timeout` for one to arrive.
  std::vector<PuppetFrame> wait_after(std::uint64_t after_seq, std::chrono::milliseconds timeout) const;
  // Frames with from_s <= host_time_s <= to_s.
  std::vector<PuppetFrame> between(double from_s, double to_s) const;
  std::optional<PuppetFrame> latest() const;

  // Wakes every waiter (server shutdown).
  void close();
  bool closed() const;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable arrived_;
  std::deque<PuppetFrame> frames_;
  std::uint64_t next_seq_ = 1;
  bool closed_ = false;
};

// The frames as a take (times relative to the first), for querying. Fewer than 2
// frames is a usage error.
Expected<Take> take_from_frames(const std::vector<PuppetFrame>& frames);

// Plays a take into a hub in real time on its own thread, at `rate_hz` (the take is
// resampled), as a device would stream it. Starting a new playback stops the old one.
class TakePlayer {
 public:
  explicit TakePlayer(LiveHub& hub) : hub_(hub) {}
  ~TakePlayer() { stop(); }
  TakePlayer(const TakePlayer&) = delete;
  TakePlayer& operator=(const TakePlayer&) = delete;

  Status play(const Take& take, double rate_hz = 60.0);
  void stop();
  bool playing() const;

 private:
  LiveHub& hub_;
  mutable std::mutex mutex_;
  std::condition_variable stop_signal_;
  bool stop_ = false;
  bool playing_ = false;
  std::thread thread_;
};

}  // namespace ps::server
