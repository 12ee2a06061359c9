// `puppetsearch serve`: the local web UI (src/server) over one index.
#include <cctype>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <thread>

#include <pthread.h>
#include <unistd.h>

#include "cli/commands.hpp"
#include "device/calibration.hpp"
#include "core/file.hpp"
#include "server/security.hpp"
#include "server/server.hpp"

namespace ps::cli {

namespace {

struct ServeArgs {
  std::string db;
  std::string web;
  std::string host = "127.0.0.1";
  int port = 8080;
  std::size_t max_upload_mb = 16;
  std::string device;  // serial port of a puppet (or the emulator's --link path)
  std::string calib;   // its calibration file
  std::string key_file;  // beyond loopback: the access key, else a random one
};

// The page's folder is built beside the program (build/<preset>/src/cli/web).
std::filesystem::path default_web_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path("web") : exe.parent_path() / "web";
}

}  // namespace

Run add_serve_command(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  auto* command = app.add_subcommand(
      "serve",
      "Serve the local web UI: the live puppet view, the virtual puppet, ranked previews and "
      "BVH export (API: docs/api.md). Stop it with Ctrl-C.");
  command->add_option("--db", args->db, "index file")->required();
  command->add_option("--port", args->port, "TCP port (0: any free one)")->capture_default_str()
      ->check(CLI::Range(0, 65535));
  command->add_option("--host", args->host,
                      "address to listen on. Beyond loopback (e.g. 0.0.0.0) clients of other machines "
                      "need the access key: open the printed http://HOST:PORT/?key=KEY once (it sets a "
                      "cookie); without it they get 401")
      ->capture_default_str();
  command->add_option("--key-file", args->key_file,
                      "beyond loopback: read the access key from this file (default: a new random one)");
  command->add_option("--web", args->web, "the page's folder (default: 'web' beside the program)");
  command->add_option("--max-upload-mb", args->max_upload_mb,
                      "largest request body, in MiB; larger ones get 413")
      ->capture_default_str()->check(CLI::Range(1, 1024));
  command->add_option("--device", args->device,
                      "a puppet's serial port (e.g. /dev/ttyACM0, or `puppetsearch emulate --link`'s "
                      "path): its frames feed the live view; needs --calib. Reconnects by itself");
  command->add_option("--calib", args->calib, "with --device: the puppet's calibration file (`puppetsearch calibrate`)");

  return [args] {
    if (args->device.empty() != args->calib.empty()) {
      return report(make_error(ErrorKind::usage, "{}",
                               args->device.empty() ? "--calib goes with --device PORT" : "--device needs --calib FILE"));
    }
    std::optional<Calibration> calibration;
    if (!args->calib.empty()) {
      auto read = read_calibration(resolve_input(args->calib));
      if (!read) return report(read.error());
      calibration = std::move(*read);
    }
    server::ServeOptions options;
    options.db = args->db;
    options.static_dir = args->web.empty() ? default_web_dir() : std::filesystem::path(args->web);
    options.host = args->host;
    options.port = args->port;
    options.max_upload_bytes = args->max_upload_mb << 20;
    if (!args->key_file.empty()) {
      auto key = read_file(resolve_input(args->key_file));
      if (!key) return report(key.error());
      std::string text = *key;
      while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
      if (text.size() < 16 || text.find_first_of(" ;,\t\r\n") != std::string::npos) {
        return report(file_error(ErrorKind::usage, args->key_file,
                                 "an access key must be one word of at least 16 characters"));
      }
      options.access_key = text;
    }
    // Ctrl-C and SIGTERM stop the server from a thread of our own (not a handler).
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);

    auto server = server::WebServer::create(options);
    if (!server) return report(server.error());
    if (auto bound = (*server)->bind(); !bound) return report(bound.error());
    if (calibration) {
      // Started before serving, so the page's first look at /api/device sees it connecting.
      (*server)->attach_device(SessionOptions{.port = args->device, .calibration = std::move(*calibration)});
      std::printf("puppetsearch: live frames from the puppet on %s\n", args->device.c_str());
    }
    const bool beyond_loopback = !server::is_loopback_address(args->host);
    if (beyond_loopback) {
      std::fprintf(stderr,
                   "puppetsearch: warning: listening on %s, not loopback: other machines can reach this "
                   "server, with the access key below\n", args->host.c_str());
    }
    std::printf("puppetsearch: serving %s on %s\n", args->db.c_str(), (*server)->url().c_str());
    if (beyond_loopback) {
      // The URL's host is this machine's name or address as the other machine knows it.
      std::printf("puppetsearch: from another machine open http://%s:%d/?key=%s once\n",
                  args->host == "0.0.0.0" || args->host == "::" ? "THIS-MACHINE" : args->host.c_str(),
                  (*server)->port(), (*server)->access_key().c_str());
    }
    std::fflush(stdout);
    server::WebServer* running = server->get();
    std::thread waiter([running, signals] {
      int received = 0;
      sigwait(&signals, &received);
      running->stop();
    });
    auto status = running->run();
    pthread_kill(waiter.native_handle(), SIGTERM);
    waiter.join();
    if (!status) return report(status.error());
    return 0;
  };
}

}  // namespace ps::cli
