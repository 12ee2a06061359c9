// Worker threads kept for the life of the process, so that a parallel step of a few
// hundred microseconds (a subspace query's ranking) does not pay for starting
// threads, which costs tens of microseconds each on these machines.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace ps {

class WorkerPool {
 public:
  // size_team_from_load: expect() sizes the team from the cores free (see expect);
  // false uses the threads asked for (tests that count the threads).
  explicit WorkerPool(bool size_team_from_load = true) : size_team_from_load_(size_team_from_load) {}
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // The pool shared by the whole process.
  static WorkerPool& shared();

  // The threads a query uses unless told otherwise: the cores this process may run on,
  // at most 8 (a ranking's parts stop paying for more), 1 when the count is unknown.
  static int default_threads() noexcept;

  // Runs `work` on up to `threads` threads, the caller's included, and returns when
  // every call that started has returned. A worker that has not started its call by
  // the time the caller's own call returns is not waited for: its call is dropped. So
  // `work` must pull its parts from shared state (a counter, a StableSplit) until none
  // is left, never own a fixed share; then a worker whose core is taken by another
  // process costs the run nothing. `work` must not throw. When another run is in
  // progress (another caller's), the extra threads are started for this run alone.
  void run(int threads, const std::function<void()>& work);

  // A hint that a run of `threads` is coming within about `within_us`: the workers it
  // needs are started or woken now and spin until then, so that the run does not wait
  // for a sleeping thread to wake (tens of microseconds on these machines). Called
  // where a query starts, before its serial steps (reading the take, its features).
  // It also sizes the team for the runs of the next 50 ms from the cores free now
  // (free_cores), so that a step is not split with a thread that cannot run.
  void expect(int threads, int within_us = 2000);

  // How many of `threads` the machine has cores free for at the moment: the cores
  // this process may use less the threads of other processes running now (Linux's
  // /proc/loadavg), at least 1. `threads` when that cannot be read.
  int free_cores(int threads) const;

  // The calling thread's place in a run: 0 for the thread that called run() (or any
  // thread not the pool's), k + 1 for the pool's worker k. The same worker serves the
  // same place from run to run, so that work split by place (StableSplit) stays on one
  // core's caches.
  static int slot() noexcept;

 private:
  void worker_loop(int index);
  void start_workers(int count);  // lock_ held: until there are `count` workers

  std::mutex run_lock_;  // one run at a time uses the kept workers
  std::mutex lock_;
  std::condition_variable wake_, finished_;
  std::vector<std::thread> workers_;
  const std::function<void()>* job_ = nullptr;
  std::uint64_t generation_ = 0;
  std::atomic<std::uint64_t> published_{0};  // generation_, readable without the lock (spinning)
  std::atomic<int> outstanding_{0};          // calls of the current run not yet returned
  std::atomic<std::int64_t> spin_until_{0};  // steady_clock ns: workers spin, not sleep, until then
  std::atomic<int> spinning_{0};             // workers spinning now (running, as far as Linux knows)
  std::atomic<int> team_{1};                 // threads runs may use, from the last expect()...
  std::atomic<std::int64_t> team_until_{0};  // ...until then (steady_clock ns)
  std::uint64_t hints_ = 0;                  // expect() calls, to wake sleeping workers
  int unclaimed_ = 0;  // calls of the current job not yet taken by a worker
  int running_ = 0;    // calls taken and not yet returned
  bool stopping_ = false;
  const bool size_team_from_load_ = true;
};

}  // namespace ps
