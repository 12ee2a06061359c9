#include "core/worker_pool.hpp"

#include <algorithm>
#include <chrono>

#include "core/spin_lock.hpp"

namespace ps {

WorkerPool::~WorkerPool() {
  {
    const std::lock_guard<std::mutex> guard(lock_);
    stopping_ = true;
    published_.store(~std::uint64_t{0}, std::memory_order_release);
  }
  wake_.notify_all();
  for (auto& worker : workers_) worker.join();
}

WorkerPool& WorkerPool::shared() {
  static WorkerPool pool;
  return pool;
}

namespace {

thread_local int current_slot = 0;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

int WorkerPool::slot() noexcept { return current_slot; }

int WorkerPool::default_threads() noexcept {
  return std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, 8);
}

void WorkerPool::worker_loop(int index) {
  current_slot = index + 1;
  std::uint64_t seen = 0, hints_seen = 0;
  std::unique_lock<std::mutex> guard(lock_);
  for (;;) {
    while (!(generation_ != seen && unclaimed_ > 0) && !stopping_) {
      // Spin briefly before sleeping (longer when a run is expected): the next parallel
      // step of a query usually follows within microseconds, and waking a sleeping
      // thread costs more than that.
      hints_seen = hints_;
      guard.unlock();
      const std::int64_t until = std::max(now_ns() + 200'000, spin_until_.load(std::memory_order_relaxed));
      while (published_.load(std::memory_order_acquire) == seen && now_ns() < until) cpu_relax();
      guard.lock();
      wake_.wait(guard, [&] { return (generation_ != seen && unclaimed_ > 0) || stopping_ || hints_ != hints_seen; });
    }
    if (stopping_) return;
    seen = generation_;
    --unclaimed_;
    ++running_;
    const std::function<void()>* job = job_;
    guard.unlock();
    (*job)();
    guard.lock();
    --running_;
    outstanding_.fetch_sub(1, std::memory_order_release);
    if (running_ == 0 && unclaimed_ == 0) finished_.notify_all();
  }
}

void WorkerPool::start_workers(int count) {
  while (static_cast<int>(workers_.size()) < count) {
    const int index = static_cast<int>(workers_.size());
    workers_.emplace_back([this, index] { worker_loop(index); });
  }
}

void WorkerPool::expect(int threads, int within_us) {
  if (threads <= 1) return;
  const std::int64_t until = now_ns() + std::int64_t{within_us} * 1000;
  if (spin_until_.load(std::memory_order_relaxed) < until) spin_until_.store(until, std::memory_order_relaxed);
  {
    const std::lock_guard<std::mutex> guard(lock_);
    start_workers(threads - 1);
    ++hints_;
  }
  wake_.notify_all();
}

void WorkerPool::run(int threads, const std::function<void()>& work) {
  if (threads <= 1) {
    work();
    return;
  }
  std::unique_lock<std::mutex> exclusive(run_lock_, std::try_to_lock);
  if (!exclusive.owns_lock()) {
    std::vector<std::thread> extra;
    for (int t = 1; t < threads; ++t) extra.emplace_back(work);
    work();
    for (auto& thread : extra) thread.join();
    return;
  }
  {
    const std::lock_guard<std::mutex> guard(lock_);
    start_workers(threads - 1);
    job_ = &work;
    unclaimed_ = threads - 1;
    outstanding_.store(threads - 1, std::memory_order_relaxed);
    ++generation_;
    published_.store(generation_, std::memory_order_release);
  }
  wake_.notify_all();
  work();
  // The workers' parts usually end within microseconds of this one; sleeping on the
  // condition variable and being woken would cost more than that.
  const std::int64_t until = now_ns() + 500'000;
  while (outstanding_.load(std::memory_order_acquire) > 0 && now_ns() < until) cpu_relax();
  std::unique_lock<std::mutex> guard(lock_);
  finished_.wait(guard, [&] { return unclaimed_ == 0 && running_ == 0; });
  job_ = nullptr;
}

}  // namespace ps
