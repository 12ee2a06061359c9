#include "core/worker_pool.hpp"

#include <algorithm>
#include <chrono>

#include <fcntl.h>
#include <sched.h>
#include <unistd.h>

#include <cstdio>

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
  // The cores this process may run on (taskset, cgroups' cpusets), not the machine's.
  int cores = static_cast<int>(std::thread::hardware_concurrency());
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (::sched_getaffinity(0, sizeof(allowed), &allowed) == 0) cores = CPU_COUNT(&allowed);
  return std::clamp(cores, 1, 8);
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
      spinning_.fetch_add(1, std::memory_order_relaxed);
      while (published_.load(std::memory_order_acquire) == seen && now_ns() < until) cpu_relax();
      spinning_.fetch_sub(1, std::memory_order_relaxed);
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

namespace {

// Threads in the running state on the whole machine (the fourth field of
// /proc/loadavg, "running/total"), or -1 when it cannot be read.
int running_threads() {
  char text[128];
  const int fd = ::open("/proc/loadavg", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  const ssize_t got = ::read(fd, text, sizeof(text) - 1);
  ::close(fd);
  if (got <= 0) return -1;
  text[got] = '\0';
  double one = 0, five = 0, fifteen = 0;
  int running = 0, total = 0;
  if (std::sscanf(text, "%lf %lf %lf %d/%d", &one, &five, &fifteen, &running, &total) != 5) return -1;
  return running;
}

}  // namespace

int WorkerPool::free_cores(int threads) const {
  const int running = running_threads();
  if (running < 0) return threads;
  // This thread and the pool's own spinning workers are running too; the rest are
  // other processes' threads, each holding a core.
  const int others = running - 1 - spinning_.load(std::memory_order_relaxed);
  return std::clamp(default_threads() - std::max(others, 0), 1, threads);
}

void WorkerPool::expect(int threads, int within_us) {
  if (threads <= 1) return;
  // A worker whose core another process holds helps only once the scheduler gives it
  // a turn, often after the caller has done the whole step alone: size the team from
  // the cores free now, for the runs of the next few milliseconds.
  const int team = size_team_from_load_ ? free_cores(threads) : threads;
  team_.store(team, std::memory_order_relaxed);
  team_until_.store(now_ns() + std::int64_t{std::max(within_us, 0)} * 1000 + 50'000'000,
                    std::memory_order_relaxed);
  if (team <= 1) return;
  threads = team;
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
  if (threads > 1 && now_ns() < team_until_.load(std::memory_order_relaxed)) {
    threads = std::min(threads, team_.load(std::memory_order_relaxed));
  }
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
  {
    // A worker that has not taken its call by now is not running (its core is busy
    // with another process, or it is still waking): the work is pulled from a shared
    // counter, so this call found nothing left for it. Its call is dropped rather than
    // waited for, which could take a whole time slice of the other process.
    const std::lock_guard<std::mutex> guard(lock_);
    outstanding_.fetch_sub(unclaimed_, std::memory_order_relaxed);
    unclaimed_ = 0;
  }
  // The workers' parts usually end within microseconds of this one; sleeping on the
  // condition variable and being woken would cost more than that.
  const std::int64_t until = now_ns() + 500'000;
  while (outstanding_.load(std::memory_order_acquire) > 0 && now_ns() < until) cpu_relax();
  std::unique_lock<std::mutex> guard(lock_);
  finished_.wait(guard, [&] { return unclaimed_ == 0 && running_ == 0; });
  job_ = nullptr;
}

}  // namespace ps
