// `puppetsearch serve`: the local web UI (src/server) over one index.
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <thread>

#include <pthread.h>
#include <unistd.h>

#include "cli/commands.hpp"
#include "device/calibration.hpp"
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
};

bool is_loopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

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
                      "address to listen on; anything but loopback exposes the index to the network")
      ->capture_default_str();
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
    if (!is_loopback(args->host)) {
      std::fprintf(stderr,
                   "puppetsearch: warning: listening on %s, not loopback: other machines can reach "
                   "this server (it still answers only to Host: localhost)\n",
                   args->host.c_str());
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
    std::printf("puppetsearch: serving %s on %s\n", args->db.c_str(), (*server)->url().c_str());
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
