#include "server/server.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fmt/format.h>

#include "server/security.hpp"
#include "server/state.hpp"

namespace ps::server {

namespace {

std::string mime_type(const std::filesystem::path& path) {
  const auto ext = path.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  return "application/octet-stream";
}

bool starts_with(const std::string& text, std::string_view prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

// Every request: the Host header first (DNS rebinding), then for POST the origin,
// the body's type and the token. Returns true when the request was refused.
bool refuse(WebServer::State& s, const httplib::Request& req, httplib::Response& res) {
  GuardedServer::request_started();
  s.maybe_reload();
  // Beyond loopback, a client of another machine first shows the access key.
  switch (remote_access(req.remote_addr, s.beyond_loopback, req.get_header_value("Cookie"),
                        req.get_param_value("key"), s.options.access_key)) {
    case Access::refused:
      send_error(res, 401, "this server listens beyond loopback: open the URL with ?key=... that "
                           "`puppetsearch serve` printed");
      return true;
    case Access::key_given:
      res.set_header("Set-Cookie", key_cookie(s.options.access_key));
      res.set_redirect("/");
      return true;
    case Access::allowed:
      break;
  }
  // A remote client with the key names this machine as it knows it; loopback ones must
  // name it localhost (DNS rebinding: a foreign page has neither the key nor the name).
  const bool remote = s.beyond_loopback && !is_loopback_address(req.remote_addr);
  const auto host = req.get_header_value("Host");
  if (!remote && !host_header_allowed(host, s.host_names, s.port)) {
    send_error(res, 403, "this server answers only to its own host name (localhost)");
    return true;
  }
  if (req.method == "GET" || req.method == "HEAD") return false;
  if (req.method != "POST") {
    send_error(res, 405, "only GET and POST are served");
    return true;
  }
  const auto origin = req.get_header_value("Origin");
  if (remote ? origin != "http://" + host : !origin_allowed(origin, s.host_names, s.port)) {
    send_error(res, 403, "POST requests must come from the page's own origin");
    return true;
  }
  const auto type = req.get_header_value("Content-Type");
  if (type != "application/json" && !starts_with(type, "application/json;")) {
    send_error(res, 415, "POST bodies must be JSON (Content-Type: application/json)");
    return true;
  }
  if (req.get_header_value(kTokenHeader) != s.options.token) {
    send_error(res, 403, fmt::format("missing or wrong {} header (reload the page)", kTokenHeader));
    return true;
  }
  return false;
}

void serve_static(WebServer::State& s, const httplib::Request& req, httplib::Response& res) {
  const auto path = static_file_path(s.static_root, req.path);
  if (!path) {
    send_error(res, 400, "not a plain path inside the page's folder");
    return;
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(*path, ec)) {
    send_error(res, 404, "no such file");
    return;
  }
  std::ifstream in(*path, std::ios::binary);
  std::stringstream body;
  body << in.rdbuf();
  std::string text = body.str();
  if (path->filename() == "index.html") {
    // The page reads the per-launch token from its own HTML; other origins cannot.
    const std::string marker = "%PUPPETSEARCH_TOKEN%";
    if (const auto at = text.find(marker); at != std::string::npos) {
      text.replace(at, marker.size(), s.options.token);
    }
    res.set_header("Cache-Control", "no-store");
  }
  res.set_content(text, mime_type(*path).c_str());
}

// httplib's default socket option on Linux is SO_REUSEPORT, with which a second server
// binds a port one already listens on (the kernel then shares the connections between
// them, and the page meets both servers' tokens). SO_REUSEADDR instead only lets a
// restarted server take the port over from connections still in TIME_WAIT.
void listener_socket_options(int sock) {
  int yes = 1;
  ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
}

// Why binding host:port failed, found by trying it again with a socket of our own
// (httplib's bind reports only that it failed).
Error bind_error(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  if (const int rc = ::getaddrinfo(host.c_str(), service.c_str(), &hints, &found); rc != 0) {
    return make_error(ErrorKind::io, "cannot listen on {} port {}: {}", host, port, ::gai_strerror(rc));
  }
  int error = 0;
  for (const addrinfo* a = found; a != nullptr; a = a->ai_next) {
    const int sock = ::socket(a->ai_family, a->ai_socktype, a->ai_protocol);
    if (sock < 0) {
      error = errno;
      continue;
    }
    listener_socket_options(sock);
    const bool bound = ::bind(sock, a->ai_addr, a->ai_addrlen) == 0;
    error = bound ? 0 : errno;
    ::close(sock);
    if (bound || error == EADDRINUSE) break;
  }
  ::freeaddrinfo(found);
  if (error == EADDRINUSE) {
    return make_error(ErrorKind::io,
                      "port {} on {} is in use (another puppetsearch serve?); pick another with --port N",
                      port, host);
  }
  if (error == EADDRNOTAVAIL) {
    return make_error(ErrorKind::io, "cannot listen on {} port {}: {} is not an address of this machine",
                      host, port, host);
  }
  if (error != 0) {
    return make_error(ErrorKind::io, "cannot listen on {} port {}: {}", host, port, std::strerror(error));
  }
  return make_error(ErrorKind::io, "cannot listen on {} port {}", host, port);
}

}  // namespace

WebServer::WebServer(std::unique_ptr<State> state) : state_(std::move(state)) {}

WebServer::~WebServer() {
  stop();
  state_->player.stop();
}

void WebServer::attach_device(SessionOptions options) {
  auto& s = *state_;
  s.device_port = options.port;
  s.device = std::make_unique<DeviceSession>(std::move(options));
  LiveHub& hub = s.hub;
  // On the session's reader thread: only the push. host_time is on the steady clock,
  // the clock of host_now_s().
  s.device->subscribe([&hub](const DeviceFrame& f) {
    hub.push(PuppetFrame{0, std::chrono::duration<double>(f.host_time.time_since_epoch()).count(), "device",
                         f.pose});
  });
  s.device->start();
}

Expected<std::unique_ptr<WebServer>> WebServer::create(const ServeOptions& given) {
  ServeOptions options = given;
  if (options.token.empty()) options.token = make_token();
  const bool beyond_loopback = !is_loopback_address(options.host);
  if (beyond_loopback && options.access_key.empty()) options.access_key = make_token();
  std::error_code ec;
  const auto root = std::filesystem::canonical(options.static_dir, ec);
  if (ec || !std::filesystem::is_regular_file(root / "index.html")) {
    return file_error(ErrorKind::io, options.static_dir.string(), "the web page's folder is missing or has no index.html (build the "
                 "puppetsearch_web target, or give --web DIR)");
  }
  auto state = std::make_unique<State>(std::move(options));
  state->maybe_reload();  // only the file's stamp, before it is loaded
  auto loaded = State::load(state->options.db);
  if (!loaded) return loaded.take_error();
  state->loaded = std::move(*loaded);
  state->static_root = root;
  state->host_names = allowed_host_names(state->options.host);
  state->beyond_loopback = beyond_loopback;

  State& s = *state;
  s.http.set_socket_options(listener_socket_options);
  s.http.set_payload_max_length(s.options.max_upload_bytes);
  s.http.set_pre_routing_handler([&s](const httplib::Request& req, httplib::Response& res) {
    return refuse(s, req, res) ? httplib::Server::HandlerResponse::Handled
                               : httplib::Server::HandlerResponse::Unhandled;
  });
  s.http.set_default_headers({{"X-Content-Type-Options", "nosniff"},
                              {"X-Frame-Options", "DENY"},
                              {"Referrer-Policy", "no-referrer"}});
  register_api(s);
  // Everything that is not the API is a file of the page's folder.
  s.http.Get(R"(/(?!api/).*)", [&s](const httplib::Request& req, httplib::Response& res) {
    serve_static(s, req, res);
  });
  s.http.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
    send_error(res, 500, "internal error");
  });
  return std::unique_ptr<WebServer>(new WebServer(std::move(state)));
}

Status WebServer::bind() {
  auto& s = *state_;
  if (s.options.port == 0) {
    s.port = s.http.bind_to_any_port(s.options.host);
    if (s.port <= 0) s.port = 0;
  } else if (s.http.bind_to_port(s.options.host, s.options.port)) {
    s.port = s.options.port;
  }
  if (s.port == 0) return bind_error(s.options.host, s.options.port);
  s.http.raise_backlog();
  return ok();
}

int WebServer::port() const { return state_->port; }

std::string WebServer::url() const {
  const auto& host = state_->options.host;
  const bool any = host == "0.0.0.0" || host == "::";
  const std::string shown = any ? "127.0.0.1" : host.find(':') != std::string::npos ? "[" + host + "]" : host;
  return fmt::format("http://{}:{}/", shown, state_->port);
}

const std::string& WebServer::token() const { return state_->options.token; }

const std::string& WebServer::access_key() const { return state_->options.access_key; }

LiveHub& WebServer::live() { return state_->hub; }

Status WebServer::run() {
  if (!state_->http.listen_after_bind()) {
    return make_error(ErrorKind::io, "the web server stopped with an error on {}", url());
  }
  return ok();
}

void WebServer::stop() {
  state_->hub.close();
  state_->http.stop();
  if (state_->device) state_->device->stop();
}

}  // namespace ps::server
