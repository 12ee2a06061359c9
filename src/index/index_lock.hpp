// The import lock: an exclusive flock on INDEX.lock beside the index, held for a whole
// import, so that two imports into one index take turns. Without it two imports of a
// new index could each create it and the second's file replace the first's while that
// one has it open, the two then sharing one -wal and -shm: a corrupt index.
//
// The lock file stays (removing it would let a third import lock a new file while the
// second still holds the old one). The kernel drops the lock when the process ends,
// however it ends.
#pragma once

#include <filesystem>
#include <functional>

#include "core/error.hpp"

namespace ps {

class IndexLock {
 public:
  // Waits while another process holds the lock, calling `waiting` once first.
  static Expected<IndexLock> acquire(const std::filesystem::path& index, const std::function<void()>& waiting);
  // The lock file of an index: INDEX.lock.
  static std::filesystem::path path_for(const std::filesystem::path& index);

  IndexLock(IndexLock&& other) noexcept;
  IndexLock& operator=(IndexLock&& other) noexcept;
  IndexLock(const IndexLock&) = delete;
  IndexLock& operator=(const IndexLock&) = delete;
  ~IndexLock();

 private:
  explicit IndexLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace ps
