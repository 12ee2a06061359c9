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

// A call that waits (at most 10 s) until `threads` calls have started: run() drops a
// worker's call that has not started when the caller's own returns, so tests that
// count the threads keep the caller's call from returning first.
void rendezvous(std::atomic<int>& arrived, int threads) {
  ++arrived;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (arrived.load() < threads && std::chrono::steady_clock::now() < until) std::this_thread::yield();
}

TEST(WorkerPool, RunsTheWorkOncePerThreadOnDistinctThreads) {
  WorkerPool pool;
  for (int threads : {1, 2, 3, 2, 4}) {
    std::mutex lock;
    std::set<std::thread::id> ids;
    int calls = 0;
    std::atomic<int> arrived{0};
    pool.run(threads, [&] {
      {
        const std::lock_guard<std::mutex> guard(lock);
        ids.insert(std::this_thread::get_id());
        ++calls;
      }
      rendezvous(arrived, threads);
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
  WorkerPool pool(false);  // the threads asked for, whatever else runs
  pool.expect(3, 1000);
  for (const int pause_us : {0, 5000, 0}) {
    std::this_thread::sleep_for(std::chrono::microseconds(pause_us));  // 5 ms: past the spin, asleep
    pool.expect(3, 1000);
    std::mutex lock;
    std::set<std::thread::id> ids;
    std::atomic<int> arrived{0};
    pool.run(3, [&] {
      {
        const std::lock_guard<std::mutex> guard(lock);
        ids.insert(std::this_thread::get_id());
      }
      rendezvous(arrived, 3);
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
    for (int round = 0; round < 20; ++round) {
      std::atomic<int> arrived{0};
      pool.run(2, [&] {
        ++calls;
        rendezvous(arrived, 2);
      });
    }
  };
  std::thread other(caller);
  caller();
  other.join();
  EXPECT_EQ(calls.load(), 2 * 20 * 2);
}

// A worker that has not started when the caller's call returns is not waited for: a
// caller whose call takes every part returns even though its workers never get to
// run theirs, and every part is still done once; the next run uses the workers again.
TEST(WorkerPool, ACallerThatTookEveryPartDoesNotWaitForWorkersThatHaveNotStarted) {
  WorkerPool pool;
  pool.run(2, [] {});  // the worker exists, then sleeps
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  int dropped = 0;
  for (int round = 0; round < 200; ++round) {
    std::atomic<int> next{0}, calls{0};
    std::atomic<long> sum{0};
    pool.run(2, [&] {
      ++calls;
      for (int i = next++; i < 100; i = next++) sum += i;
    });
    ASSERT_EQ(sum.load(), 99L * 100 / 2);
    ASSERT_GE(calls.load(), 1);
    ASSERT_LE(calls.load(), 2);
    dropped += calls.load() == 1 ? 1 : 0;
  }
  // A sleeping worker takes tens of microseconds to wake, the caller's 100 additions
  // far less: some of its calls were dropped rather than waited for.
  EXPECT_GT(dropped, 0);
  std::atomic<int> arrived{0};
  pool.run(2, [&] { rendezvous(arrived, 2); });
  EXPECT_EQ(arrived.load(), 2);
}

// expect() sizes the team from the cores free: never more threads than asked for or
// than this process may use, never fewer than one, and the runs that follow keep to it.
TEST(WorkerPool, ExpectSizesTheTeamFromTheFreeCores) {
  WorkerPool pool;
  for (const int asked : {1, 2, 3, 16}) {
    const int free = pool.free_cores(asked);
    EXPECT_GE(free, 1);
    EXPECT_LE(free, std::min(asked, WorkerPool::default_threads()));
  }
  pool.expect(16, 1000);
  std::atomic<int> calls{0};
  pool.run(16, [&] {
    ++calls;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // time for every worker to join
  });
  EXPECT_GE(calls.load(), 1);
  EXPECT_LE(calls.load(), WorkerPool::default_threads());
}

// The caller is place 0 and the pool's workers keep their places from run to run, so
// that a StableSplit gives each thread the same parts every time.
TEST(WorkerPool, EachThreadKeepsItsSlotFromRunToRun) {
  WorkerPool pool;
  std::vector<std::thread::id> by_slot(3);
  for (int round = 0; round < 20; ++round) {
    std::mutex lock;
    std::set<int> slots;
    std::atomic<int> arrived{0};
    pool.run(3, [&] {
      rendezvous(arrived, 3);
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
