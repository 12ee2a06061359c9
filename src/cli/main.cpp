// puppetsearch: find motion capture clips by acting them out with a puppet.
// This is the command line; each subcommand lives in its own file.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "app/query.hpp"
#include "cli/commands.hpp"

namespace ps::cli {

ReadOptions InputOptions::read_options() const {
  ReadOptions options;
  if (!asf.empty()) options.asf_path = resolve_input(asf);
  if (bvh_unit_m > 0) options.bvh_unit_m = bvh_unit_m;
  if (!animation.empty()) options.animation = animation;
  return options;
}

Expected<const JointMapping*> InputOptions::load_mapping(JointMapping& storage) const {
  if (map.empty()) return static_cast<const JointMapping*>(nullptr);
  auto read = read_joint_mapping(resolve_input(map));
  if (!read) return read.take_error();
  storage = std::move(*read);
  return static_cast<const JointMapping*>(&storage);
}

void add_candidates_option(CLI::App& command, int& candidates) {
  command
      .add_option("--candidates", candidates,
                  fmt::format("the candidate stage: rank DTW only among the N behaviours nearest the query's pose "
                              "sequence (-1: automatic, on for DTW and fuse-dtw-msm in indexes of {} behaviours or "
                              "more, keeping 4% and at least 2048; 0: off; N: any index and method)",
                              kCandidateStageFrom))
      ->capture_default_str()
      ->check(CLI::Range(-1, kMaxCandidates));
}

LoadOptions load_options_for(int candidates) {
  LoadOptions load;
  if (candidates > 0) load.candidates_from = 1;  // asked for on an index of any size
  return load;
}

void add_input_options(CLI::App& command, InputOptions& options) {
  command.add_option("--asf", options.asf,
                     "ASF skeleton for .amc files (default: the .asf in the same folder whose "
                     "name is the longest prefix of the AMC's name)");
  command.add_option("--bvh-unit", options.bvh_unit_m,
                     "metres per BVH length unit (default: guessed from the skeleton's height)")
      ->check(CLI::PositiveNumber);
  command.add_option("--animation", options.animation,
                     "which animation of an FBX, glTF or Collada file: its name or its number "
                     "from 0 (default: the first; FILE#N also picks animation N; import takes "
                     "every animation without it)");
  command.add_option("--map", options.map,
                     "JSON file mapping feature joints to skeleton joints, e.g. "
                     "{\"left_hand\": \"LeftWrist\"}");
}

std::filesystem::path& data_dir() {
  static std::filesystem::path dir = [] {
    if (const char* env = std::getenv("PUPPETSEARCH_DATA"); env != nullptr && *env != '\0') {
      return std::filesystem::path(env);
    }
    return std::filesystem::path(PUPPETSEARCH_DEFAULT_DATA_DIR);
  }();
  return dir;
}

std::filesystem::path resolve_input(const std::string& path) {
  const std::filesystem::path given(path);
  std::error_code ec;
  if (given.is_relative() && !std::filesystem::exists(given, ec) &&
      std::filesystem::exists(data_dir() / given, ec)) {
    return data_dir() / given;
  }
  return given;
}

// "START:END" in source frames, 0-based, END exclusive; either side may be empty.
Expected<std::pair<int, int>> parse_frame_range(const std::string& text, int frames) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    return make_error(ErrorKind::usage, "--range must be START:END (frames, END exclusive), got '{}'",
                      text);
  }
  auto number = [](std::string_view part, int fallback) -> std::optional<int> {
    if (part.empty()) return fallback;
    int value = 0;
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), value);
    if (ec != std::errc() || end != part.data() + part.size()) return std::nullopt;
    return value;
  };
  const auto start = number(std::string_view(text).substr(0, colon), 0);
  const auto end = number(std::string_view(text).substr(colon + 1), frames);
  if (!start || !end) {
    return make_error(ErrorKind::usage, "--range must be START:END with integers, got '{}'", text);
  }
  // A caller that does not know the clip's length passes INT_MAX: no frame count is
  // printed then, only what is wrong.
  const bool known_length = frames != std::numeric_limits<int>::max();
  if (*start < 0) {
    return make_error(ErrorKind::usage, "--range {}: START must be 0 or more (frames are 0-based)",
                      text);
  }
  if (*start >= *end) {
    return make_error(ErrorKind::usage,
                      "--range {}: START must be before END (START:END in frames, END exclusive)",
                      text);
  }
  if (known_length && *end > frames) {
    return make_error(ErrorKind::usage,
                      "--range {} is outside the clip's frames 0:{} (END is exclusive)", text,
                      frames);
  }
  return std::pair{*start, *end};
}

Status refuse_overwriting_input(const std::filesystem::path& output,
                                const std::filesystem::path& input) {
  std::error_code ec;
  if (!std::filesystem::exists(output, ec)) return ok();  // a new file replaces nothing
  if (std::filesystem::equivalent(output, input, ec)) {
    return file_error(ErrorKind::usage, output.string(),
                      "is the input file {}: refusing to overwrite it (write to another file)",
                      input.string());
  }
  return ok();
}

void require_finite_numbers(CLI::App& app) {
  const CLI::Validator finite(
      [](std::string& text) {
        double value = 0;
        if (CLI::detail::lexical_cast(text, value) && !std::isfinite(value)) {
          return "must be a finite number, got '" + text + "'";
        }
        return std::string();
      },
      "");
  for (CLI::Option* option : app.get_options()) {
    if (option->get_type_name().rfind("FLOAT", 0) == 0) option->check(finite);
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    require_finite_numbers(*sub);
  }
}

int report(const Error& error) {
  std::fprintf(stderr, "puppetsearch: %s\n", error.describe().c_str());
  return exit_code(error.kind);
}

}  // namespace ps::cli

int main(int argc, char** argv) {
  CLI::App app{
      "puppetsearch: find motion capture clips by acting them out with a puppet.\n"
      "Exit status: 0 ok, 2 usage, 3 bad input file, 4 I/O error, 5 unsupported input.",
      "puppetsearch"};
  app.set_version_flag("--version", PUPPETSEARCH_VERSION);
  std::string data;
  app.add_option("--data", data,
                 "data folder for relative input paths (default: $PUPPETSEARCH_DATA, else "
                 "../shared/mocap beside the checkout)");
  app.require_subcommand(1);

  std::map<CLI::App*, ps::cli::Run> runs;
  auto add = [&](ps::cli::Run (*factory)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    ps::cli::Run run = factory(app);
    runs[app.get_subcommands({})[before]] = std::move(run);
  };
  add(&ps::cli::add_info_command);
  add(&ps::cli::add_convert_command);
  add(&ps::cli::add_import_command);
  add(&ps::cli::add_behaviors_command);
  add(&ps::cli::add_stats_command);
  add(&ps::cli::add_query_command);
  add(&ps::cli::add_export_command);
  add(&ps::cli::add_eval_command);
  add(&ps::cli::add_bench_command);
  add(&ps::cli::add_serve_command);
  add(&ps::cli::add_emulate_command);
  add(&ps::cli::add_calibrate_command);
  add(&ps::cli::add_record_command);
  ps::cli::require_finite_numbers(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  if (!data.empty()) ps::cli::data_dir() = data;
  for (auto* command : app.get_subcommands()) {
    if (const auto it = runs.find(command); it != runs.end()) return it->second();
  }
  return 2;
}
