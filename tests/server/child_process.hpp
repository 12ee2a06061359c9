// A program run by a test (the puppetsearch CLI): its stdout and stderr are collected
// on a thread of their own (so it never blocks or dies writing to a closed pipe), and
// it is stopped when the object goes, also when an assertion fails on the way.
#pragma once

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ps::server::test {

class ChildProcess {
 public:
  ChildProcess(const std::string& program, const std::vector<std::string>& args) {
    int fds[2];
    if (::pipe(fds) != 0) return;
    // Built before fork: the child of a threaded process may only exec.
    std::vector<char*> argv{const_cast<char*>(program.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fds[1], 1);
      ::dup2(fds[1], 2);
      ::close(fds[0]);
      ::close(fds[1]);
      ::execv(program.c_str(), argv.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    const int fd = fds[0];
    reader_ = std::thread([this, fd] {
      char buffer[4096];
      for (ssize_t got; (got = ::read(fd, buffer, sizeof buffer)) > 0;) {
        std::lock_guard lock(mutex_);
        output_.append(buffer, static_cast<std::size_t>(got));
      }
      ::close(fd);
    });
  }
  ~ChildProcess() {
    stop(SIGTERM);
    if (reader_.joinable()) reader_.join();
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  std::string output() const {
    std::lock_guard lock(mutex_);
    return output_;
  }

  // Waits up to `timeout` for the output to hold `text`; returns whether it does.
  bool wait_for_output(const std::string& text, std::chrono::milliseconds timeout) const {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (output().find(text) == std::string::npos) {
      if (std::chrono::steady_clock::now() > until || exited()) return output().find(text) != std::string::npos;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return true;
  }

  // Sends `signal` and waits up to 5 s for the exit (then SIGKILL); returns the
  // waitpid status, or -1 when it was killed or never ran.
  int stop(int signal) {
    if (pid_ <= 0) return status_;
    ::kill(pid_, signal);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!exited() && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
      pid_ = -1;
      status_ = -1;
    }
    return status_;
  }

 private:
  bool exited() const {
    if (pid_ <= 0) return true;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) != pid_) return false;
    pid_ = -1;
    status_ = status;
    return true;
  }

  mutable pid_t pid_ = -1;
  mutable int status_ = -1;
  mutable std::mutex mutex_;
  std::string output_;
  std::thread reader_;
};

}  // namespace ps::server::test
