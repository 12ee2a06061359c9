#include "core/worker_pool.hpp"

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <thread>

#include <gtest/gtest.h>

namespace ps {
namespace {

TEST(WorkerPool, RunsTheWorkOncePerThreadOnDistinctThreads) {
  WorkerPool pool;
  for (int threads : {1, 2, 3, 2, 4}) {
    std::mutex lock;
    std::set<std::thread::id> ids;
    int calls = 0;
    pool.run(threads, [&] {
      const std::lock_guard<std::mutex> guard(lock);
      ids.insert(std::this_thread::get_id());
      ++calls;
    });
    EXPECT_EQ(calls, threads);
    EXPECT_EQ(static_cast<int>(ids.size()), threads);
    EXPECT_EQ(ids.count(std::this_thread::get_id()), 1u);
  }
}

TEST(WorkerPool, SharesWorkThroughACounterAndWaitsForAll) {
  WorkerPool pool;
  for (int round = 0; round < 50; ++round) {
    std::atomic<int> next{0};
    std::atomic<long> sum{0};
    pool.run(2, [&] {
      for (int i = next++; i < 1000; i = next++) sum += i;
    });
    ASSERT_EQ(sum.load(), 999L * 1000 / 2) << "round " << round;
  }
}

// expect() starts the workers a run will need and wakes sleeping ones; runs after it,
// soon or once the workers have gone back to sleep, still use every thread once.
TEST(WorkerPool, RunsAfterAnExpectedRunUseEveryThread) {
  WorkerPool pool;
  pool.expect(3, 1000);
  for (const int pause_us : {0, 5000, 0}) {
    std::this_thread::sleep_for(std::chrono::microseconds(pause_us));  // 5 ms: past the spin, asleep
    pool.expect(3, 1000);
    std::mutex lock;
    std::set<std::thread::id> ids;
    pool.run(3, [&] {
      const std::lock_guard<std::mutex> guard(lock);
      ids.insert(std::this_thread::get_id());
    });
    EXPECT_EQ(ids.size(), 3u) << "after a pause of " << pause_us << " us";
  }
  pool.expect(1);  // nothing to get ready
  int calls = 0;
  pool.run(1, [&] { ++calls; });
  EXPECT_EQ(calls, 1);
}

TEST(WorkerPool, TwoCallersAtOnceBothFinish) {
  WorkerPool pool;
  std::atomic<int> calls{0};
  auto caller = [&] {
    for (int round = 0; round < 20; ++round) pool.run(2, [&] { ++calls; });
  };
  std::thread other(caller);
  caller();
  other.join();
  EXPECT_EQ(calls.load(), 2 * 20 * 2);
}

}  // namespace
}  // namespace ps
