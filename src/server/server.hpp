// `puppetsearch serve`: the local web UI's HTTP server (cpp-httplib). It serves the
// page's static folder and the JSON API of docs/api.md over one loaded index, and
// carries the live puppet frames (live.hpp) to the page as server-sent events. A
// puppet on a serial port (attach_device) is one more source of those frames.
//
// Checks on every request (security.hpp): the Host header must be the server's own;
// POST requests must come from the page's own origin, carry JSON and the per-launch
// token in the X-Puppetsearch-Token header (the page finds it in index.html); bodies
// above max_upload_bytes are answered with 413. Listening beyond loopback, a client of
// another machine must first present the access key (it cannot read it from the page).
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>

#include "core/error.hpp"
#include "device/device_session.hpp"
#include "server/limits.hpp"
#include "server/live.hpp"

namespace ps::server {

struct ServeOptions {
  std::filesystem::path db;          // the index
  std::filesystem::path static_dir;  // the page's files (index.html, app.js, three.module.js)
  std::string host = "127.0.0.1";    // address to bind
  int port = 8080;                   // 0: any free port (see WebServer::port)
  std::size_t max_upload_bytes = std::size_t{16} << 20;  // request bodies, 413 above
  std::string token;                 // empty: a random one
  // Listening beyond loopback: the key a client of another machine must present
  // (security.hpp: remote_access); empty: a random one. Unused on loopback.
  std::string access_key;
  double live_rate_hz = 60.0;        // take playback rate into the live view
  ConnectionLimits limits;           // connections, time-outs, live streams (limits.hpp)
};

constexpr const char* kTokenHeader = "X-Puppetsearch-Token";

class WebServer {
 public:
  // Opens and loads the index and checks the static folder; binds nothing yet.
  static Expected<std::unique_ptr<WebServer>> create(const ServeOptions& options);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  // Binds the address; afterwards port() is the real port.
  Status bind();
  int port() const;
  std::string url() const;
  const std::string& token() const;
  const std::string& access_key() const;  // empty on loopback
  // Every live source pushes its frames here (a device session's subscriber too).
  LiveHub& live();

  // Connects a puppet: a DeviceSession on options.port whose calibrated frames enter
  // the live stream (source "device") and whose state GET /api/device reports. The
  // session starts now, reconnects by itself, and stops with stop() or the server.
  // Call once, before run().
  void attach_device(SessionOptions options);

  // Serves until stop() (from another thread or a signal handler's thread).
  Status run();
  void stop();

  struct State;

 private:
  explicit WebServer(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace ps::server
