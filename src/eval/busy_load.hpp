// Busy processes on the other cores, for bench's loaded rows: a user's machine is never
// idle (a build, a browser, Blender on its main thread), and a worker thread whose core
// is taken must not stall a query.
#pragma once

#include <sys/types.h>

#include <vector>

#include "core/error.hpp"

namespace ps {

class BusyLoad {
 public:
  // One process spinning on each core this process may use but the one it runs on,
  // each pinned to its core and gone after `max_seconds` whatever happens (or when
  // this process dies). None on a single core.
  static Expected<BusyLoad> start(double max_seconds);

  BusyLoad() = default;
  BusyLoad(BusyLoad&& other) noexcept : pids_(std::move(other.pids_)) { other.pids_.clear(); }
  BusyLoad& operator=(BusyLoad&& other) noexcept;
  BusyLoad(const BusyLoad&) = delete;
  BusyLoad& operator=(const BusyLoad&) = delete;
  ~BusyLoad() { stop(); }

  int processes() const { return static_cast<int>(pids_.size()); }
  void stop();  // kills and reaps them

 private:
  std::vector<pid_t> pids_;
};

}  // namespace ps
