#include "eval/busy_load.hpp"

#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace ps {

namespace {

double now_s() {
  timespec t{};
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// In the child: nothing but system calls and arithmetic (the parent has threads).
[[noreturn]] void spin_on(int core, double until_s) {
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(core, &one);
  ::sched_setaffinity(0, sizeof(one), &one);
  volatile unsigned long sink = 0;
  while (now_s() < until_s) {
    for (int i = 0; i < 100000; ++i) sink = sink * 2862933555777941757UL + 3037000493UL;
  }
  ::_exit(0);
}

}  // namespace

BusyLoad& BusyLoad::operator=(BusyLoad&& other) noexcept {
  if (this != &other) {
    stop();
    pids_ = std::move(other.pids_);
    other.pids_.clear();
  }
  return *this;
}

Expected<BusyLoad> BusyLoad::start(double max_seconds) {
  BusyLoad load;
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (::sched_getaffinity(0, sizeof(allowed), &allowed) != 0) {
    return make_error(ErrorKind::io, "busy load: cannot read the cores this process may use: {}", std::strerror(errno));
  }
  const int mine = ::sched_getcpu();
  const double until = now_s() + max_seconds;
  for (int core = 0; core < CPU_SETSIZE; ++core) {
    if (!CPU_ISSET(core, &allowed) || core == mine) continue;
    const pid_t pid = ::fork();
    if (pid < 0) {
      return make_error(ErrorKind::io, "busy load: cannot start a process: {}", std::strerror(errno));
    }
    if (pid == 0) spin_on(core, until);
    load.pids_.push_back(pid);
  }
  return load;
}

void BusyLoad::stop() {
  for (const pid_t pid : pids_) ::kill(pid, SIGKILL);
  for (const pid_t pid : pids_) {
    while (::waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
    }
  }
  pids_.clear();
}

}  // namespace ps
