// Stillness, automatic start and stop, and the frame queue (see recorder.hpp).
#include "device/recorder.hpp"

#include <algorithm>
#include <cmath>

namespace ps {

bool StillnessDetector::add(double t, const std::vector<double>& values) {
  samples_.emplace_back(t, values);
  // Keep just over one window so the oldest sample is at least window_s old.
  while (samples_.size() > 2 && t - samples_[1].first >= window_s_) samples_.pop_front();
  if (t - samples_.front().first < window_s_) return false;
  for (std::size_t i = 0; i < values.size(); ++i) {
    double low = values[i], high = values[i];
    for (const auto& [time, v] : samples_) {
      low = std::min(low, v[i]);
      high = std::max(high, v[i]);
    }
    if (high - low > tolerance_) return false;
  }
  return true;
}

std::vector<double> StillnessDetector::recent_mean(double span_s) const {
  if (samples_.empty()) return {};
  std::vector<double> sum(samples_.back().second.size(), 0.0);
  int count = 0;
  for (auto it = samples_.rbegin(); it != samples_.rend(); ++it) {
    if (count > 0 && samples_.back().first - it->first > span_s) break;
    for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += it->second[i];
    ++count;
  }
  for (double& v : sum) v /= count;
  return sum;
}

std::vector<double> pose_signature(const PuppetPose& pose) {
  std::vector<double> values(kPuppetAngleCount + 3);
  for (int i = 0; i < kPuppetAngleCount; ++i) values[static_cast<std::size_t>(i)] = puppet_angle(pose, i);
  const Eigen::AngleAxisd aa(pose.torso.normalized());
  const Vec3 v = aa.axis() * aa.angle() * (180.0 / 3.14159265358979323846);
  for (int k = 0; k < 3; ++k) values[static_cast<std::size_t>(kPuppetAngleCount + k)] = v[k];
  return values;
}

Recorder::Recorder(RecorderOptions options)
    : options_(options), still_(options.still_s, options.still_tolerance_deg) {}

double Recorder::seconds() const {
  return take_.times_s.empty() ? 0.0 : take_.times_s.back() - take_.times_s.front();
}

void Recorder::start() {
  if (state_ != State::waiting) return;
  state_ = State::recording;
  for (const auto& [t, pose] : pre_roll_) {
    take_.times_s.push_back(t);
    take_.poses.push_back(pose);
  }
  pre_roll_.clear();
}

void Recorder::stop() {
  if (state_ == State::recording) state_ = State::done;
}

void Recorder::add(const DeviceFrame& frame) {
  if (state_ == State::done) return;
  PuppetPose pose = frame.pose;
  if (options_.stage) pose.torso = Quat::Identity();
  double t = frame.host_time_s;
  const auto& times = take_.times_s;
  if (!times.empty() && t <= times.back()) t = times.back() + 1e-4;  // keep times increasing
  if (state_ == State::waiting) {
    if (!pre_roll_.empty() && t <= pre_roll_.back().first) t = pre_roll_.back().first + 1e-4;
    pre_roll_.emplace_back(t, pose);
    while (!pre_roll_.empty() && t - pre_roll_.front().first > options_.pre_roll_s) pre_roll_.pop_front();
    if (!options_.automatic) return;
    const auto signature = pose_signature(pose);
    if (!rest_) rest_ = signature;
    for (std::size_t i = 0; i < signature.size(); ++i) {
      if (std::abs(signature[i] - (*rest_)[i]) > options_.start_threshold_deg) {
        start();
        break;
      }
    }
    return;
  }
  take_.times_s.push_back(t);
  take_.poses.push_back(pose);
  if (t - take_.times_s.front() >= options_.max_s) stop();
  if (!options_.automatic) return;
  if (still_.add(t, pose_signature(pose))) {
    if (still_since_ < 0) still_since_ = t - options_.still_s;
    stop();
  }
}

Expected<Take> Recorder::take() const {
  Take take = take_;
  if (options_.automatic && still_since_ >= 0) {
    // Cut the still tail that ended the take, but for a short hold.
    const double keep_until = still_since_ + options_.pre_roll_s;
    while (take.times_s.size() > 2 && take.times_s.back() > keep_until) {
      take.times_s.pop_back();
      take.poses.pop_back();
    }
  }
  if (take.times_s.size() < 2) {
    return make_error(ErrorKind::usage, "the recording has {} samples; a take needs at least 2",
                      take.times_s.size());
  }
  const double t0 = take.times_s.front();
  for (double& t : take.times_s) t -= t0;
  for (std::size_t i = 1; i < take.times_s.size(); ++i) {
    if (take.times_s[i] - take.times_s[i - 1] > options_.gap_s) {
      take.gaps.push_back({take.times_s[i - 1], take.times_s[i]});
    }
  }
  for (PuppetPose& p : take.poses) p.torso.normalize();
  if (auto valid = validate_take(take); !valid) return valid.take_error();
  return take;
}

void FrameQueue::push(const DeviceFrame& frame) {
  {
    std::lock_guard lock(mutex_);
    frames_.push_back(frame);
  }
  ready_.notify_one();
}

std::vector<DeviceFrame> FrameQueue::pop(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  ready_.wait_for(lock, timeout, [&] { return !frames_.empty(); });
  std::vector<DeviceFrame> out;
  out.swap(frames_);
  return out;
}

}  // namespace ps
