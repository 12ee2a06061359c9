// The web server's limits (docs/api.md, "Limits"): what one client may hold.
#pragma once

#include <chrono>
#include <cstddef>

namespace ps::server {

struct ConnectionLimits {
  std::size_t workers = 64;                          // connections served at once
  std::chrono::milliseconds request_deadline{10000};  // line, headers and body of one request
  std::chrono::milliseconds read_timeout{5000};      // silence within a request
  std::chrono::milliseconds write_timeout{5000};     // a client that stops reading
  std::chrono::milliseconds keep_alive{5000};        // idle between requests
  std::size_t keep_alive_requests = 100;             // requests on one connection
  int listen_backlog = 128;
  std::size_t max_streams = 4;                       // GET /api/live/stream at once; 503 beyond
  // Queries run one at a time; this many may run or wait their turn, 503 beyond, so
  // a client posting many cannot hold every worker waiting for the query lock.
  std::size_t max_queued_queries = 8;
};

}  // namespace ps::server
