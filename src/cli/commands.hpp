// The subcommands of the `puppetsearch` program. Each registers its options on the
// app and returns the function that runs it (returning the process exit status).
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "core/error.hpp"
#include "features/feature_joints.hpp"
#include "io/read_options.hpp"

namespace ps {
struct LoadOptions;  // app/query.hpp
}  // namespace ps

namespace ps::cli {

using Run = std::function<int()>;

// Options every command that reads motion files shares.
struct InputOptions {
  std::string asf;        // --asf FILE
  double bvh_unit_m = 0;  // --bvh-unit, 0 = guess
  std::string map;        // --map FILE
  std::string animation;  // --animation NAME|N (FBX, glTF, Collada)
  ReadOptions read_options() const;
  // The --map file read into `storage`: a pointer to it, or null without --map.
  Expected<const JointMapping*> load_mapping(JointMapping& storage) const;
};
void add_input_options(CLI::App& command, InputOptions& options);

// The data folder: --data, else $PUPPETSEARCH_DATA, else ../shared/mocap beside the
// checkout. A relative input path that does not exist is also looked up there.
std::filesystem::path& data_dir();
std::filesystem::path resolve_input(const std::string& path);

// "START:END" frames of a clip with `frames` frames, 0-based, END exclusive; either
// side may be empty. Usage error when malformed or outside the clip.
Expected<std::pair<int, int>> parse_frame_range(const std::string& text, int frames);

// A usage error if writing `output` would overwrite `input` (the same file under
// another spelling, through a symbolic or hard link): an atomic rename over the input
// would replace the data being read.
Status refuse_overwriting_input(const std::filesystem::path& output,
                                const std::filesystem::path& input);

// `--candidates N` of query and eval (QuerySettings::candidates), and the load options
// that go with it: N > 0 asks for a candidate stage on an index of any size.
void add_candidates_option(CLI::App& command, int& candidates);
ps::LoadOptions load_options_for(int candidates);

// Adds a check to every floating-point option of the app and its subcommands that
// the value is finite: CLI11's range checks pass "nan" (each comparison is false).
void require_finite_numbers(CLI::App& app);

// Prints "puppetsearch: <what>" to stderr and returns the kind's exit code.
int report(const Error& error);

Run add_info_command(CLI::App& app);
Run add_convert_command(CLI::App& app);
Run add_export_command(CLI::App& app);
Run add_import_command(CLI::App& app);
Run add_behaviors_command(CLI::App& app);
Run add_stats_command(CLI::App& app);
Run add_query_command(CLI::App& app);
Run add_eval_command(CLI::App& app);
Run add_bench_command(CLI::App& app);
Run add_serve_command(CLI::App& app);
Run add_emulate_command(CLI::App& app);
Run add_calibrate_command(CLI::App& app);
Run add_record_command(CLI::App& app);

}  // namespace ps::cli
