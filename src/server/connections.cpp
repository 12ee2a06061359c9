#include "server/connections.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace ps::server {

namespace {

using Clock = std::chrono::steady_clock;

thread_local GuardedStream* current_stream = nullptr;

// httplib's pool, with the server told when a connection waits, starts and ends.
class GuardedQueue final : public httplib::TaskQueue {
 public:
  GuardedQueue(GuardedServer& server, std::size_t workers) : server_(server), pool_(workers) {}
  void enqueue(std::function<void()> fn) override {
    server_.connection_queued();
    pool_.enqueue([this, fn = std::move(fn)] {
      server_.connection_started();
      fn();
      server_.connection_finished();
    });
  }
  void shutdown() override { pool_.shutdown(); }

 private:
  GuardedServer& server_;
  httplib::ThreadPool pool_;
};

void address_of(socket_t sock, bool peer, std::string& ip, int& port) {
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  auto* a = reinterpret_cast<sockaddr*>(&addr);
  if ((peer ? ::getpeername(sock, a, &len) : ::getsockname(sock, a, &len)) != 0) return;
  char host[NI_MAXHOST];
  char service[NI_MAXSERV];
  if (::getnameinfo(a, len, host, sizeof host, service, sizeof service, NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host;
    port = std::atoi(service);
  }
}

}  // namespace

// One connection: reads wait at most read_timeout and never past the request's
// deadline (which cut() moves to now); writes wait at most write_timeout.
class GuardedStream final : public httplib::Stream {
 public:
  GuardedStream(GuardedServer& server, socket_t sock) : server_(server), sock_(sock) {}

  // A new request may begin: its deadline starts now, and it may be cut for another.
  void arm() {
    deadline_ = (Clock::now() + server_.limits().request_deadline).time_since_epoch().count();
    server_.reading(this, true);
  }
  void cut() {
    deadline_ = 0;
    evicted_ = true;
  }
  bool evicted() const { return evicted_; }
  GuardedServer& server() const { return server_; }
  bool was_cut() const { return expired_; }

  bool is_readable() const override {
    if (buffered_ < filled_) return true;
    return wait(POLLIN, server_.limits().read_timeout, true);
  }
  bool is_writable() const override { return wait(POLLOUT, server_.limits().write_timeout, false); }

  ssize_t read(char* ptr, size_t size) override {
    if (buffered_ == filled_) {
      if (!wait(POLLIN, server_.limits().read_timeout, true)) return -1;
      // httplib reads header lines a byte at a time: a small buffer spares the calls.
      if (size >= sizeof buffer_) return recv_some(ptr, size);
      const ssize_t got = recv_some(buffer_, sizeof buffer_);
      if (got <= 0) return got;
      buffered_ = 0;
      filled_ = static_cast<std::size_t>(got);
    }
    const std::size_t n = std::min(size, filled_ - buffered_);
    std::memcpy(ptr, buffer_ + buffered_, n);
    buffered_ += n;
    return static_cast<ssize_t>(n);
  }

  ssize_t write(const char* ptr, size_t size) override {
    // The answer has begun: no longer a slow reader to make room by.
    server_.reading(this, false);
    if (!is_writable()) return -1;
    ssize_t sent;
    do {
      sent = ::send(sock_, ptr, size, MSG_NOSIGNAL);
    } while (sent < 0 && errno == EINTR);
    return sent;
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override { address_of(sock_, true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { address_of(sock_, false, ip, port); }
  socket_t socket() const override { return sock_; }

  // Waits up to `timeout` for data (or the server stopping, or the deadline).
  bool wait_for_request() const { return wait(POLLIN, server_.limits().keep_alive, true); }

 private:
  ssize_t recv_some(char* ptr, size_t size) {
    ssize_t got;
    do {
      got = ::recv(sock_, ptr, size, 0);
    } while (got < 0 && errno == EINTR);
    return got;
  }

  // Polls in short slices so that a cut, a deadline or the server stopping is seen.
  bool wait(short events, std::chrono::milliseconds timeout, bool deadline_applies) const {
    const auto until = Clock::now() + timeout;
    for (;;) {
      if (server_.svr_sock_ == INVALID_SOCKET) return false;
      const auto now = Clock::now();
      if (deadline_applies && now.time_since_epoch().count() >= deadline_.load()) {
        if (!expired_ && !evicted_) server_.cut_off_++;
        expired_ = true;
        return false;
      }
      if (now >= until) return false;
      const auto slice = std::min<Clock::duration>(until - now, std::chrono::milliseconds(100));
      pollfd p{sock_, events, 0};
      const int r = ::poll(&p, 1, static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(slice).count()) + 1);
      if (r > 0) return (p.revents & (events | POLLHUP | POLLERR)) != 0;
      if (r < 0 && errno != EINTR) return false;
    }
  }

  GuardedServer& server_;
  socket_t sock_;
  std::atomic<Clock::rep> deadline_{0};
  mutable bool expired_ = false;
  bool evicted_ = false;  // under the server's mutex
  char buffer_[4096];
  std::size_t buffered_ = 0;
  std::size_t filled_ = 0;
};

GuardedServer::GuardedServer(ConnectionLimits limits) : limits_(limits) {
  new_task_queue = [this] { return new GuardedQueue(*this, limits_.workers); };
}

void GuardedServer::raise_backlog() {
  const socket_t sock = svr_sock_;
  // listen() again on a listening socket only sets its backlog (Linux).
  if (sock != INVALID_SOCKET) ::listen(sock, limits_.listen_backlog);
}

bool GuardedServer::process_and_close_socket(socket_t sock) {
  GuardedStream stream(*this, sock);
  current_stream = &stream;
  bool ok = false;
  for (std::size_t count = limits_.keep_alive_requests; count > 0; --count) {
    stream.arm();
    if (!stream.wait_for_request()) break;
    bool closed = false;
    ok = process_request(stream, count == 1, closed, nullptr);
    if (!ok || closed || stream.was_cut()) break;
  }
  {
    std::lock_guard lock(mutex_);
    reading_.remove(&stream);
    if (stream.evicted()) --cuts_pending_;
  }
  current_stream = nullptr;
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  return ok;
}

void GuardedServer::reading(GuardedStream* stream, bool on) {
  std::lock_guard lock(mutex_);
  reading_.remove(stream);
  if (on) {
    reading_.push_back(stream);
    make_room();
  }
}

void GuardedServer::make_room() {
  // Every worker busy and connections wait: the longest readers make room, one for
  // each waiting connection (counting those already cut and on their way out).
  while (busy_ + queued_ > limits_.workers && cuts_pending_ < queued_ && !reading_.empty()) {
    reading_.front()->cut();
    reading_.pop_front();
    ++cuts_pending_;
    cut_off_++;
  }
}

void GuardedServer::connection_queued() {
  std::lock_guard lock(mutex_);
  ++queued_;
  make_room();
}

void GuardedServer::connection_started() {
  std::lock_guard lock(mutex_);
  --queued_;
  ++busy_;
}

void GuardedServer::connection_finished() {
  std::lock_guard lock(mutex_);
  --busy_;
}

void GuardedServer::request_started() {
  if (current_stream != nullptr) current_stream->server().reading(current_stream, false);
}

}  // namespace ps::server
