// A lock for critical sections of a few dozen instructions shared by the threads of
// one query (the ranking's top list). A contended std::mutex puts the waiter to sleep,
// and waking it costs tens of microseconds on these machines: as much as a whole
// ranking's share of work. Meets BasicLockable, so std::lock_guard works with it.
#pragma once

#include <atomic>
#include <thread>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace ps {

// Tells the core this thread is waiting on a flag (x86's pause: less power, and the
// other hyperthread or the lock's holder gets the pipeline).
inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#endif
}

class SpinLock {
 public:
  void lock() noexcept {
    for (int spins = 0; flag_.test_and_set(std::memory_order_acquire); ++spins) {
      while (flag_.test(std::memory_order_relaxed)) {
        if (spins++ > 4096) {
          std::this_thread::yield();  // the holder was descheduled: let it run
        } else {
          cpu_relax();
        }
      }
    }
  }
  bool try_lock() noexcept { return !flag_.test_and_set(std::memory_order_acquire); }
  void unlock() noexcept { flag_.clear(std::memory_order_release); }

 private:
  std::atomic_flag flag_;  // clear: unlocked (C++20 value-initialises it clear)
};

}  // namespace ps
