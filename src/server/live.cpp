#include "server/live.hpp"

#include <algorithm>

#include "puppet/retarget.hpp"

namespace ps::server {

double host_now_s() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

std::uint64_t LiveHub::push(PuppetFrame frame) {
  std::uint64_t seq = 0;
  {
    std::lock_guard lock(mutex_);
    if (!frames_.empty() && frame.host_time_s <= frames_.back().host_time_s) {
      frame.host_time_s = frames_.back().host_time_s + 1e-6;
    }
    frame.seq = seq = next_seq_++;
    frames_.push_back(std::move(frame));
    const double oldest = frames_.back().host_time_s - kHistorySeconds;
    while (frames_.size() > 1 && frames_.front().host_time_s < oldest) frames_.pop_front();
  }
  arrived_.notify_all();
  return seq;
}

std::vector<PuppetFrame> LiveHub::wait_after(std::uint64_t after_seq,
                                             std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  arrived_.wait_for(lock, timeout, [&] {
    return closed_ || (!frames_.empty() && frames_.back().seq > after_seq);
  });
  std::vector<PuppetFrame> out;
  for (auto it = frames_.rbegin(); it != frames_.rend() && it->seq > after_seq; ++it) {
    out.push_back(*it);
  }
  std::reverse(out.begin(), out.end());
  return out;
}

std::vector<PuppetFrame> LiveHub::between(double from_s, double to_s) const {
  std::lock_guard lock(mutex_);
  std::vector<PuppetFrame> out;
  for (const auto& frame : frames_) {
    if (frame.host_time_s >= from_s && frame.host_time_s <= to_s) out.push_back(frame);
  }
  return out;
}

std::optional<PuppetFrame> LiveHub::latest() const {
  std::lock_guard lock(mutex_);
  if (frames_.empty()) return std::nullopt;
  return frames_.back();
}

void LiveHub::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  arrived_.notify_all();
}

bool LiveHub::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

Expected<Take> take_from_frames(const std::vector<PuppetFrame>& frames) {
  if (frames.size() < 2) {
    return make_error(ErrorKind::usage, "{} live frame(s) in that time; a query needs at least 2",
                      frames.size());
  }
  Take take;
  take.source = "live";
  for (const auto& frame : frames) {
    take.times_s.push_back(frame.host_time_s - frames.front().host_time_s);
    take.poses.push_back(frame.pose);
  }
  return take;
}

Status TakePlayer::play(const Take& take, double rate_hz) {
  auto poses = resample_take(take, rate_hz);
  if (!poses) return poses.take_error();
  stop();
  std::lock_guard lock(mutex_);
  stop_ = false;
  playing_ = true;
  thread_ = std::thread([this, poses = std::move(*poses), rate_hz] {
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(static_cast<double>(k) / rate_hz));
      {
        std::unique_lock wait_lock(mutex_);
        if (stop_signal_.wait_until(wait_lock, due, [this] { return stop_; })) break;
      }
      hub_.push(PuppetFrame{0, host_now_s(), "take", poses[k]});
    }
    std::lock_guard done_lock(mutex_);
    playing_ = false;
  });
  return ok();
}

void TakePlayer::stop() {
  std::thread old;
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    old = std::move(thread_);
  }
  stop_signal_.notify_all();
  if (old.joinable()) old.join();
}

bool TakePlayer::playing() const {
  std::lock_guard lock(mutex_);
  return playing_;
}

}  // namespace ps::server
