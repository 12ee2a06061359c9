#include "index/index_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace ps {

std::filesystem::path IndexLock::path_for(const std::filesystem::path& index) {
  auto out = index;
  out += ".lock";
  return out;
}

Expected<IndexLock> IndexLock::acquire(const std::filesystem::path& index, const std::function<void()>& waiting) {
  const auto file = path_for(index);
  const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) {
    const int code = errno;
    return file_error(ErrorKind::io, file.string(), "cannot create the import lock: {}", std::strerror(code));
  }
  IndexLock lock(fd);
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return lock;
  if (errno != EWOULDBLOCK) {
    const int code = errno;
    return file_error(ErrorKind::io, file.string(), "cannot lock for the import: {}", std::strerror(code));
  }
  if (waiting) waiting();
  while (::flock(fd, LOCK_EX) != 0) {
    if (errno == EINTR) continue;
    const int code = errno;
    return file_error(ErrorKind::io, file.string(), "cannot lock for the import: {}", std::strerror(code));
  }
  return lock;
}

IndexLock::IndexLock(IndexLock&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

IndexLock& IndexLock::operator=(IndexLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

IndexLock::~IndexLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the flock
}

}  // namespace ps
