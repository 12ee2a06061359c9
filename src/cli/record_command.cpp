// `puppetsearch record`: record one performance of the puppet into a take file.
#include <memory>

#include "cli/commands.hpp"
#include "cli/device_live.hpp"

namespace ps::cli {

Run add_record_command(CLI::App& app) {
  struct Args {
    RecordSettings settings;
    std::string output;
  };
  auto args = std::make_shared<Args>();
  auto* command = app.add_subcommand(
      "record",
      "Record the puppet into a take file (*.take.csv), with a live angle readout. Press Enter "
      "to start and to stop, or use --auto");
  add_record_options(*command, args->settings);
  command->add_option("-o,--output", args->output, "take file to write")->required();
  return [args] {
    auto take = record_performance(args->settings);
    if (!take) return report(take.error());
    if (auto written = write_take(*take, args->output); !written) return report(written.error());
    std::printf("wrote %s (%d samples, %.2f s)\n", args->output.c_str(), take->samples(),
                take->times_s.back());
    return 0;
  };
}

}  // namespace ps::cli
