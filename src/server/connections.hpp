// The server's connections, bounded so that no client can hold the others up:
// httplib's own connection loop reads with a per-recv time-out only (a client sending
// one header byte every few seconds keeps a worker for ever) and has a fixed pool of
// eight workers and a listen backlog of five. GuardedServer replaces that loop:
//  - a request (line, headers and body) must arrive within request_deadline of the
//    connection opening or of the previous answer, else the connection is cut;
//  - when every worker is busy and another connection waits, the connection that has
//    been reading its request longest is cut at once to make room;
//  - writes time out after write_timeout (a client that stops reading);
//  - the listen backlog is raised after binding.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <list>
#include <mutex>

#include "server/limits.hpp"

// After Eigen: <resolv.h>, which it pulls in, defines a macro `_res`.
#include <httplib.h>

namespace ps::server {

class GuardedStream;

class GuardedServer : public httplib::Server {
 public:
  explicit GuardedServer(ConnectionLimits limits);
  const ConnectionLimits& limits() const { return limits_; }

  // After bind_to_port: the listen backlog (httplib listens with 5).
  void raise_backlog();
  // Connections cut so far (deadline passed, or evicted for another).
  std::size_t cut_off() const { return cut_off_.load(); }

  // The task queue's bookkeeping (connections.cpp).
  void connection_queued();
  void connection_started();
  void connection_finished();
  // From a request handler: the request is in, so this connection is no longer one
  // to cut to make room (its body may still be read, under the deadline).
  static void request_started();

 private:
  friend class GuardedStream;
  // Overrides httplib's loop (a private virtual may be overridden; it is not called).
  bool process_and_close_socket(socket_t sock) override;
  void reading(GuardedStream* stream, bool on);
  void make_room();  // under mutex_

  ConnectionLimits limits_;
  std::mutex mutex_;
  std::list<GuardedStream*> reading_;  // oldest first
  std::size_t queued_ = 0;
  std::size_t busy_ = 0;
  std::size_t cuts_pending_ = 0;  // cut for room, not yet finished
  std::atomic<std::size_t> cut_off_{0};
};

}  // namespace ps::server
