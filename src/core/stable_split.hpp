// Parts of a parallel pass handed out so that each thread takes the same parts from one
// pass to the next, and so finds their data in its own core's caches: on these
// machines a two-thread ranking whose parts went to whichever thread came first ran
// barely 1.4x faster than one thread, as each core re-read from memory what the other
// had cached the query before. Each thread slot owns an even, contiguous share of the
// parts and takes them in order; once its own are done it takes the others' from
// their far end, so a core that runs slower (they do not always run at one speed)
// delays the pass by a part at most.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

namespace ps {

class StableSplit {
 public:
  StableSplit(int parts, int slots) : slots_(slots < 1 ? 1 : slots), shares_(new Share[static_cast<std::size_t>(slots_)]) {
    for (int s = 0; s < slots_; ++s) {
      const auto front = static_cast<std::uint64_t>(static_cast<std::int64_t>(parts) * s / slots_);
      const auto back = static_cast<std::uint64_t>(static_cast<std::int64_t>(parts) * (s + 1) / slots_);
      shares_[static_cast<std::size_t>(s)].range.store(front << 32 | back, std::memory_order_relaxed);
    }
  }

  // The next part for the thread in `slot` (any int: taken modulo the slots, so that
  // threads sharing a slot only lose the caching, never a part), or -1 once every part
  // has been taken. Each part is returned exactly once over all callers.
  int next(int slot) {
    const int own = ((slot % slots_) + slots_) % slots_;
    if (const int part = take(own, true); part >= 0) return part;
    for (int k = 1; k < slots_; ++k) {
      if (const int part = take((own + k) % slots_, false); part >= 0) return part;
    }
    return -1;
  }

 private:
  // From the front of a share (its owner) or from its back (a helper).
  int take(int slot, bool front_end) {
    auto& range = shares_[static_cast<std::size_t>(slot)].range;
    std::uint64_t now = range.load(std::memory_order_relaxed);
    for (;;) {
      const std::uint64_t front = now >> 32, back = now & 0xffffffffu;
      if (front >= back) return -1;
      const std::uint64_t taken = front_end ? (front + 1) << 32 | back : front << 32 | (back - 1);
      if (range.compare_exchange_weak(now, taken, std::memory_order_relaxed)) {
        return static_cast<int>(front_end ? front : back - 1);
      }
    }
  }

  struct alignas(64) Share {  // one cache line each: the owners do not contend
    std::atomic<std::uint64_t> range{0};  // front << 32 | back: parts [front, back) not yet taken
  };
  int slots_;
  std::unique_ptr<Share[]> shares_;
};

}  // namespace ps
