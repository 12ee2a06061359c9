// `puppetsearch emulate`: a stand-in puppet on a pseudo-terminal, so that calibrate,
// record, query and the web UI run without hardware.
#include <csignal>
#include <cstdio>
#include <memory>
#include <thread>

#include "cli/commands.hpp"
#include "device/emulator.hpp"

namespace ps::cli {

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

}  // namespace

Run add_emulate_command(CLI::App& app) {
  struct Args {
    std::string take, calib, script, link;
    bool pty = true;
    double duration_s = 0;
    EmulatorOptions options;
    int rate = PUPPET_DEFAULT_RATE_HZ;
  };
  auto args = std::make_shared<Args>();
  auto* command = app.add_subcommand(
      "emulate",
      "Run a stand-in puppet on a pseudo-terminal: it answers the protocol's commands and "
      "streams a take as raw device frames in real time. Prints the pty's path; runs until "
      "interrupted (or --duration)");
  auto* take = command->add_option("--take", args->take, "the take to perform (*.take.csv)");
  auto* script = command->add_option("--script", args->script,
                                     "a scripted performance instead of a take: 'calibration' (the "
                                     "T-pose, then each joint turned +90 degrees in turn)")
                     ->check(CLI::IsMember({"calibration"}));
  take->excludes(script);
  command->add_option("--calib", args->calib,
                      "calibration to invert (angles -> pot readings); default: nominal, "
                      "mid-scale offsets, 270 degrees over the pot's range");
  command->add_flag("--pty", args->pty, "serve on a pseudo-terminal (the only transport; the default)");
  command->add_option("--link", args->link, "keep a symlink at this path pointing at the current pty");
  command->add_option("--rate", args->rate, "sampling rate in Hz (the host may change it)")
      ->capture_default_str()->check(CLI::Range(1, static_cast<int>(PUPPET_MAX_RATE_HZ)));
  auto& o = args->options;
  command->add_option("--garbage", o.garbage_rate, "chance per frame of a burst of garbage bytes before it")
      ->check(CLI::Range(0.0, 1.0));
  command->add_option("--corrupt", o.corrupt_rate, "chance per frame of one byte of it being changed")
      ->check(CLI::Range(0.0, 1.0));
  command->add_option("--drop", o.drop_rate, "chance per frame of it not being sent")
      ->check(CLI::Range(0.0, 1.0));
  command->add_option("--over-scale", o.over_scale_rate,
                      "chance per frame of one pot reading above full scale (in an otherwise sound frame)")
      ->check(CLI::Range(0.0, 1.0));
  command->add_option("--disconnect-after", o.disconnect_after_s,
                      "vanish after this many seconds (once), like an unplugged board")
      ->check(CLI::NonNegativeNumber);
  command->add_option("--reconnect-after", o.reconnect_after_s, "seconds to stay away after --disconnect-after")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  command->add_flag("--loop", o.loop, "play the take again and again (default: hold its last pose)");
  command->add_option("--lead-in", o.lead_in_s, "hold the first pose this many seconds before playing")
      ->check(CLI::NonNegativeNumber);
  command->add_option("--speed", o.speed, "real-time factor (device timestamps stay nominal)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  command->add_flag("--stream", o.stream_at_start, "stream from the start, before any START command");
  command->add_flag("!--no-imu", o.imu, "report no orientation sensor");
  command->add_option("--seed", o.seed, "seed of the fault injection")->capture_default_str();
  command->add_option("--duration", args->duration_s, "stop after this many seconds (default: until interrupted)")
      ->check(CLI::NonNegativeNumber);

  return [args] {
    EmulatorOptions options = args->options;
    if (args->take.empty() == args->script.empty()) {
      return report(make_error(ErrorKind::usage, "give one of --take FILE or --script calibration"));
    }
    if (!args->take.empty()) {
      auto read = read_take(resolve_input(args->take));
      if (!read) return report(read.error());
      options.take = std::move(*read);
    } else {
      options.take = calibration_performance();
    }
    if (!args->calib.empty()) {
      auto calibration = read_calibration(resolve_input(args->calib));
      if (!calibration) return report(calibration.error());
      options.calibration = *calibration;
    }
    options.rate_hz = static_cast<std::uint16_t>(args->rate);
    options.link = args->link;
    auto emulator = Emulator::create(std::move(options));
    if (!emulator) return report(emulator.error());
    std::printf("%s\n", (*emulator)->slave_path().c_str());
    if (!args->link.empty()) std::printf("%s\n", args->link.c_str());
    std::fflush(stdout);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::thread timer;
    if (args->duration_s > 0) {
      timer = std::thread([&] {
        const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(args->duration_s);
        while (!g_stop && std::chrono::steady_clock::now() < until) {
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        g_stop = true;
      });
    }
    Status ran = (*emulator)->run(g_stop, [](const std::string& line) {
      std::fprintf(stderr, "emulate: %s\n", line.c_str());
    });
    g_stop = true;
    if (timer.joinable()) timer.join();
    const EmulatorStats s = (*emulator)->stats();
    std::fprintf(stderr,
                 "emulate: %llu frames, %llu dropped, %llu spoiled, %llu over full scale, %llu garbage bursts, "
                 "%d disconnects\n",
                 static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.dropped),
                 static_cast<unsigned long long>(s.spoiled), static_cast<unsigned long long>(s.over_scale),
                 static_cast<unsigned long long>(s.garbage_bursts), s.disconnects);
    if (!ran) return report(ran.error());
    return 0;
  };
}

}  // namespace ps::cli
