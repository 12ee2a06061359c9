#include "core/isolated.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <chrono>
#include <cstring>

namespace ps {

namespace {

bool write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t wrote = ::write(fd, data, size);
    if (wrote < 0 && errno == EINTR) continue;
    if (wrote <= 0) return false;
    data += wrote;
    size -= static_cast<std::size_t>(wrote);
  }
  return true;
}

// The AddressSanitizer of GCC 12 and clang 14 does not lock its allocator around fork:
// a child forked while another thread allocates can wait forever on the allocator's
// lock. Under it, a process with other threads (import's readers) runs the step
// in-process instead. (clang names the sanitizer through __has_feature only.)
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kForkNeedsOneThread = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kForkNeedsOneThread = true;
#else
constexpr bool kForkNeedsOneThread = false;
#endif
#else
constexpr bool kForkNeedsOneThread = false;
#endif

int thread_count() {
  FILE* status = std::fopen("/proc/self/status", "re");
  if (status == nullptr) return -1;
  char line[256];
  int threads = -1;
  while (std::fgets(line, sizeof(line), status) != nullptr) {
    if (std::sscanf(line, "Threads: %d", &threads) == 1) break;
  }
  std::fclose(status);
  return threads;
}

}  // namespace

Expected<std::string> run_isolated(const std::function<std::string()>& work, const std::string& file,
                                   double timeout_s) {
  if (kForkNeedsOneThread && thread_count() != 1) return work();
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    return file_error(ErrorKind::io, file, "cannot create a pipe to read it in a child process: {}",
                      std::strerror(errno));
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return file_error(ErrorKind::io, file, "cannot start a child process to read it: {}", std::strerror(errno));
  }
  if (pid == 0) {
    ::close(fds[0]);
    std::string out;
    try {
      out = work();
    } catch (...) {
      ::_exit(3);
    }
    // A length first, so that the parent tells a whole answer from a cut one.
    const std::uint64_t size = out.size();
    const bool sent = write_all(fds[1], reinterpret_cast<const char*>(&size), sizeof(size)) &&
                      write_all(fds[1], out.data(), out.size());
    ::_exit(sent ? 0 : 4);  // no exit handlers: they belong to the parent
  }
  ::close(fds[1]);
  std::string bytes;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  bool timed_out = false;
  char buffer[1 << 16];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1 << 30)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) continue;  // the deadline is checked above
    const ssize_t got = ::read(fds[0], buffer, sizeof(buffer));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;  // EOF: the child is done (or dead)
    bytes.append(buffer, static_cast<std::size_t>(got));
  }
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) {
    return file_error(ErrorKind::bad_input, file, "reading it did not finish within {} s (stopped)", timeout_s);
  }
  std::uint64_t size = 0;
  if (WIFSIGNALED(status) || !WIFEXITED(status) || WEXITSTATUS(status) != 0 || bytes.size() < sizeof(size)) {
    // Killed by a signal, or (under a sanitizer, which catches the signal) exited.
    const std::string how = WIFSIGNALED(status) ? ::strsignal(WTERMSIG(status))
                            : WIFEXITED(status)  ? fmt::format("exit status {}", WEXITSTATUS(status))
                                                 : std::string("no answer");
    return file_error(ErrorKind::bad_input, file,
                      "the reader crashed on it ({}): the file is malformed in a way the library "
                      "cannot handle",
                      how);
  }
  std::memcpy(&size, bytes.data(), sizeof(size));
  if (size != bytes.size() - sizeof(size)) {
    return file_error(ErrorKind::internal, file, "the reader's child process sent {} bytes of {}",
                      bytes.size() - sizeof(size), size);
  }
  return bytes.substr(sizeof(size));
}

}  // namespace ps
