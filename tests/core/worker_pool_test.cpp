#include "core/worker_pool.hpp"
#include "core/stable_split.hpp"

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <vector>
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

// The caller is place 0 and the pool's workers keep their places from run to run, so
// that a StableSplit gives each thread the same parts every time.
TEST(WorkerPool, EachThreadKeepsItsSlotFromRunToRun) {
  WorkerPool pool;
  std::vector<std::thread::id> by_slot(3);
  for (int round = 0; round < 20; ++round) {
    std::mutex lock;
    std::set<int> slots;
    pool.run(3, [&] {
      const int slot = WorkerPool::slot();
      const std::lock_guard<std::mutex> guard(lock);
      slots.insert(slot);
      ASSERT_GE(slot, 0);
      ASSERT_LT(slot, 3);
      if (round == 0) by_slot[static_cast<std::size_t>(slot)] = std::this_thread::get_id();
      EXPECT_EQ(by_slot[static_cast<std::size_t>(slot)], std::this_thread::get_id()) << "round " << round;
    });
    EXPECT_EQ(slots, (std::set<int>{0, 1, 2}));
  }
  EXPECT_EQ(WorkerPool::slot(), 0);
}

// Alone, a slot takes its own even share in order, then the others' from their ends.
TEST(StableSplit, OneThreadTakesItsShareThenTheOthersFromTheirEnds) {
  StableSplit split(10, 2);  // shares [0, 5) and [5, 10)
  std::vector<int> order;
  for (int p = split.next(1); p >= 0; p = split.next(1)) order.push_back(p);
  EXPECT_EQ(order, (std::vector<int>{5, 6, 7, 8, 9, 4, 3, 2, 1, 0}));
  EXPECT_EQ(split.next(0), -1);
  StableSplit none(0, 4);
  EXPECT_EQ(none.next(2), -1);
}

// Under contention every part is taken exactly once, whatever slots the threads claim
// (out of range or shared ones included).
TEST(StableSplit, ThreadsTakeEveryPartExactlyOnce) {
  WorkerPool pool;
  for (const int parts : {1, 7, 32, 1000}) {
    for (const int slots : {1, 2, 3}) {
      StableSplit split(parts, slots);
      std::vector<std::atomic<int>> taken(static_cast<std::size_t>(parts));
      pool.run(4, [&] {
        const int slot = WorkerPool::slot() * 5 - 3;  // -3, 2, 7, 12: modulo the slots
        for (int p = split.next(slot); p >= 0; p = split.next(slot)) taken[static_cast<std::size_t>(p)]++;
      });
      for (int p = 0; p < parts; ++p) {
        ASSERT_EQ(taken[static_cast<std::size_t>(p)].load(), 1) << parts << " parts, " << slots << " slots, part " << p;
      }
    }
  }
}

}  // namespace
}  // namespace ps
