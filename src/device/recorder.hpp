// Turning a live stream of frames into a take: stillness detection, automatic start
// (when the puppet moves) and stop (after about a second of stillness), the stage
// mode (orientation held upright), and a queue that hands frames from the session's
// reader thread to the thread that records them.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <vector>

#include "device/device_session.hpp"
#include "puppet/take_file.hpp"

namespace ps {

// Whether a set of values stayed within `tolerance` (max - min, per value) for the
// last `window_s` seconds.
class StillnessDetector {
 public:
  StillnessDetector(double window_s, double tolerance) : window_s_(window_s), tolerance_(tolerance) {}
  // Adds the values at time t (non-decreasing); returns whether they are still now.
  bool add(double t, const std::vector<double>& values);
  // Means over the most recent `span_s` seconds (at least the last sample).
  std::vector<double> recent_mean(double span_s) const;
  void clear() { samples_.clear(); }

 private:
  double window_s_, tolerance_;
  std::deque<std::pair<double, std::vector<double>>> samples_;
};

// The values the detectors look at for a pose: the 14 angles and the torso's
// rotation vector, all in degrees.
std::vector<double> pose_signature(const PuppetPose& pose);

struct RecorderOptions {
  bool automatic = false;       // start on motion, stop on stillness; else start()/stop()
  bool stage = false;           // hold the orientation upright (identity)
  double start_threshold_deg = 4.0;  // automatic: a move this far from the rest pose starts it
  double still_s = 1.0;         // automatic: stop after this long without motion ...
  double still_tolerance_deg = 1.5;  // ... of more than this
  double pre_roll_s = 0.25;     // automatic: keep this much from before the start
  double max_s = 600;           // stop anyway after this long
  double gap_s = 0.25;          // samples further apart than this mark a gap in the take
};

class Recorder {
 public:
  explicit Recorder(RecorderOptions options);
  enum class State { waiting, recording, done };

  void add(const DeviceFrame& frame);
  void start();  // manual start (also allowed in automatic mode)
  void stop();
  State state() const { return state_; }
  int samples() const { return static_cast<int>(take_.times_s.size()); }
  double seconds() const;

  // The take recorded: times from its first sample, strictly increasing; the
  // trailing still second of an automatic stop is cut to pre_roll_s; stretches with
  // no samples for longer than gap_s are listed in its gaps.
  Expected<Take> take() const;

 private:
  RecorderOptions options_;
  State state_ = State::waiting;
  std::optional<std::vector<double>> rest_;  // automatic: the pose it waits to leave
  std::deque<std::pair<double, PuppetPose>> pre_roll_;
  StillnessDetector still_;
  double still_since_ = -1;  // time of the first sample of the current still stretch
  Take take_;
};

// Frames from the session thread to a consumer thread.
class FrameQueue {
 public:
  void push(const DeviceFrame& frame);
  // Waits up to `timeout` for frames; returns what is there (maybe nothing).
  std::vector<DeviceFrame> pop(std::chrono::milliseconds timeout);

 private:
  std::mutex mutex_;
  std::condition_variable ready_;
  std::vector<DeviceFrame> frames_;
};

}  // namespace ps
