// `puppetsearch calibrate`: the guided calibration of a puppet on the terminal (the
// paper, section 3): the T-pose, then each joint turned by +90 degrees in turn, each
// captured when the puppet is still (or on Enter).
#include <cmath>
#include <cstdio>
#include <memory>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/device_live.hpp"
#include "device/calibration.hpp"

namespace ps::cli {

namespace {

// What to do for each pot, in take-column order: the spec's positive direction.
constexpr const char* kTurns[kPotCount] = {
    "raise the LEFT arm from horizontal towards overhead (shoulder abduction)",
    "swing the LEFT arm forward (shoulder flexion)",
    "roll the LEFT upper arm about its length, its top turning forward (shoulder twist)",
    "bend the LEFT elbow, the forearm coming forward (elbow flexion)",
    "raise the RIGHT arm from horizontal towards overhead (shoulder abduction)",
    "swing the RIGHT arm forward (shoulder flexion)",
    "roll the RIGHT upper arm about its length, its top turning forward (shoulder twist)",
    "bend the RIGHT elbow, the forearm coming forward (elbow flexion)",
    "swing the LEFT leg forward (hip flexion)",
    "move the LEFT leg out to the puppet's left (hip abduction)",
    "bend the LEFT knee, the shank going back (knee flexion)",
    "swing the RIGHT leg forward (hip flexion)",
    "move the RIGHT leg out to the puppet's right (hip abduction)",
    "bend the RIGHT knee, the shank going back (knee flexion)",
};

// A joint counts as turned once its pot is this far from the T-pose (in nominal
// degrees); then the next still moment is captured.
constexpr double kMovedDeg = 20.0;
constexpr double kStillCounts = 40.0;  // max - min over the still window

struct Args {
  std::string device, output;
  double timeout_s = 10, step_timeout_s = 120, still_s = 0.5, turn_deg = 90;
};

struct Capture {
  std::array<double, PUPPET_POT_COUNT> raw{};
  Quat sensor = Quat::Identity();
  bool saturated = false;
};

// Waits for a still moment (after pot `pot` left the T-pose reading, unless pot < 0)
// or Enter, and returns the mean readings over its last part. Times are the device's,
// so an emulator running faster than real time works too.
Expected<Capture> capture(LiveDevice& device, EnterKey& enter, const Args& args, int pot,
                          const std::array<double, PUPPET_POT_COUNT>& tpose) {
  StillnessDetector still(args.still_s, kStillCounts);
  bool moved = pot < 0;
  bool saturated = false;
  Quat sensor = Quat::Identity();
  double t = 0;
  std::optional<std::uint32_t> last_us;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(args.step_timeout_s);
  auto finish = [&]() -> Expected<Capture> {
    const auto mean = still.recent_mean(args.still_s / 2);
    if (mean.empty()) return make_error(ErrorKind::io, "no samples from the device to capture");
    Capture c;
    std::copy(mean.begin(), mean.end(), c.raw.begin());
    c.sensor = sensor;
    c.saturated = saturated;
    return c;
  };
  while (true) {
    for (const DeviceFrame& f : device.frames()) {
      const std::uint32_t step = last_us ? f.device_time_us - *last_us : 0u;
      last_us = f.device_time_us;
      if (step > 1000000u) still.clear();  // the device restarted
      else t += step / 1e6;
      std::vector<double> raw(f.raw.pots, f.raw.pots + PUPPET_POT_COUNT);
      saturated |= (f.flags & PUPPET_FLAG_ADC_SATURATED) != 0;
      if ((f.flags & PUPPET_FLAG_IMU_PRESENT) != 0) sensor = sample_quaternion(f.raw).normalized();
      if (!moved && std::abs(raw[static_cast<std::size_t>(pot)] - tpose[static_cast<std::size_t>(pot)]) *
                            kNominalGainDegPerCount > kMovedDeg) {
        moved = true;
        still.clear();
      }
      if (still.add(t, raw) && moved) return finish();
      if (pot >= 0) {
        live_line(device, fmt::format("  reading {:6.0f}  ({:+.0f} counts from the T-pose){}",
                                      raw[static_cast<std::size_t>(pot)],
                                      raw[static_cast<std::size_t>(pot)] - tpose[static_cast<std::size_t>(pot)],
                                      moved ? ", hold it still" : ""));
      }
    }
    device.print_status();
    if (enter.pressed()) return finish();
    if (std::chrono::steady_clock::now() > deadline) {
      return make_error(ErrorKind::io, "no still {} within {} s; run calibrate again",
                        pot < 0 ? "T-pose" : "turned joint", args.step_timeout_s);
    }
  }
}

}  // namespace

Run add_calibrate_command(CLI::App& app) {
  auto args = std::make_shared<Args>();
  auto* command = app.add_subcommand(
      "calibrate",
      "Calibrate the puppet, guided on the terminal: hold the T-pose, then turn each joint by "
      "+90 degrees in the spec's positive direction, one at a time. Each pose is captured when "
      "the puppet is still (or when you press Enter). Writes a calibration file (JSON)");
  command->add_option("--device", args->device, "the puppet's serial port, e.g. /dev/ttyACM0")->required();
  command->add_option("-o,--output", args->output, "calibration file to write")->required();
  command->add_option("--timeout", args->timeout_s, "seconds to wait for the device's HELLO")
      ->capture_default_str()->check(CLI::PositiveNumber);
  command->add_option("--step-timeout", args->step_timeout_s, "seconds to wait for each pose")
      ->capture_default_str()->check(CLI::PositiveNumber);
  command->add_option("--still", args->still_s, "seconds the puppet must be still for a capture")
      ->capture_default_str()->check(CLI::Range(0.1, 10.0));
  command->add_option("--turn", args->turn_deg, "the angle each joint is turned by, in degrees")
      ->capture_default_str()->check(CLI::Range(20.0, 180.0));

  return [args] {
    LiveDevice device({.port = args->device, .calibration = {}});
    auto hello = device.connect(args->timeout_s);
    if (!hello) return report(hello.error());
    EnterKey enter;
    CalibrationReadings readings;
    readings.turn_deg = args->turn_deg;
    std::fprintf(stderr, "hold the puppet upright in the T-pose (arms out sideways, legs straight down) "
                         "and keep it still\n");
    auto tpose = capture(device, enter, *args, -1, {});
    if (!tpose) return report(tpose.error());
    readings.tpose_raw = tpose->raw;
    readings.tpose_sensor = tpose->sensor;
    readings.saturated = tpose->saturated;
    std::fprintf(stderr, "T-pose captured\n");
    for (int pot = 0; pot < kPotCount; ++pot) {
      std::fprintf(stderr, "%d/%d: from the T-pose, %s by %.0f degrees and hold it (or press Enter)\n",
                   pot + 1, kPotCount, kTurns[pot], args->turn_deg);
      auto turned = capture(device, enter, *args, pot, readings.tpose_raw);
      if (!turned) return report(turned.error());
      readings.turned_raw[static_cast<std::size_t>(pot)] = turned->raw;
      readings.saturated |= turned->saturated;
      std::fprintf(stderr, "%scaptured: %+.0f counts; now bring it back to the T-pose\n",
                   ::isatty(2) != 0 ? "\r\033[K" : "",
                   turned->raw[static_cast<std::size_t>(pot)] - readings.tpose_raw[static_cast<std::size_t>(pot)]);
    }
    CalibrationResult result = compute_calibration(readings);
    result.calibration.device_name = hello_name(*hello);
    result.calibration.device_id = hello->device_id;
    for (const auto& warning : result.warnings) std::fprintf(stderr, "warning: %s\n", warning.c_str());
    if (auto written = write_calibration(result.calibration, args->output); !written) {
      return report(written.error());
    }
    std::printf("wrote %s (%zu warnings)\n", args->output.c_str(), result.warnings.size());
    return 0;
  };
}

}  // namespace ps::cli
