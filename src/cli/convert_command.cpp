// `puppetsearch convert IN OUT`: any clip, or a frame range of it, out as BVH, FBX or glTF,
// optionally resampled, optionally re-expressed on another rig (rest pose, up axis,
// BVH length unit) with the same joint positions (features/rig_expression.hpp).
#include <charconv>
#include <cstdio>
#include <memory>

#include "cli/commands.hpp"
#include "features/resample.hpp"
#include "features/rig_expression.hpp"
#include "io/assimp_reader.hpp"
#include "io/bvh.hpp"
#include "io/motion_writer.hpp"
#include "io/motion_file.hpp"

namespace ps::cli {

namespace {

struct ConvertArgs {
  std::string input;
  std::string output;
  std::string range;
  double fps = 0;
  std::string rest = "as-is";
  std::string up = "y";
  std::string unit;  // empty: the writer's own (BVH: centimetres)
  InputOptions input_options;
};

}  // namespace

Run add_convert_command(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  auto* command = app.add_subcommand("convert", "Write a clip, or a frame range of it, as BVH, FBX or glTF");
  command->add_option("IN", args->input,
                      "motion file (.bvh, .amc, .fbx, .gltf, .glb, .dae; FILE#N is animation N)")
      ->required();
  command->add_option("OUT", args->output,
                      "output file, in the format of its extension: .bvh, .fbx (ASCII FBX), .gltf "
                      "(and its .bin) or .glb (written atomically)")
      ->required();
  command->add_option("--range", args->range,
                      "frames START:END of the input, 0-based, END exclusive (e.g. 120:480)");
  command->add_option("--fps", args->fps, "resample to this frame rate (slerp of rotations)")
      ->check(CLI::Range(0.1, 10000.0));  // the frame rates a BVH file may declare
  command->add_option("--rest", args->rest,
                      "rest pose of the written rig, the motion unchanged: as-is, a-pose (arms and "
                      "forearms 45 degrees down) or along-x (every bone along its joint's local +X)")
      ->check(CLI::IsMember({"as-is", "a-pose", "along-x"}));
  command->add_option("--up", args->up, "up axis of the written rig: y, or z (the whole motion turned to stand along +Z)")
      ->check(CLI::IsMember({"y", "z"}));
  command->add_option("--unit", args->unit, "length unit of a written BVH: m, cm (the default), mm or inch")
      ->check(CLI::IsMember({"m", "cm", "mm", "inch"}));
  add_input_options(*command, args->input_options);
  return [args] {
    const std::string ext = std::filesystem::path(args->output).extension().string();
    const auto format = ext.size() > 1 ? parse_motion_format(ext.substr(1)) : std::nullopt;
    if (!format) {
      return report(make_error(ErrorKind::usage, "output '{}' must end in .bvh, .fbx, .gltf or .glb",
                               args->output));
    }
    if (!args->unit.empty() && *format != MotionFormat::bvh) {
      return report(make_error(ErrorKind::usage, "--unit is for BVH output; {} carries its own unit", args->output));
    }
    const auto input = resolve_input(args->input);
    for (const auto& output : written_files(args->output, *format)) {
      if (auto refused = refuse_overwriting_input(output, split_animation_address(input).file); !refused) {
        return report(refused.error());
      }
    }
    auto clip = read_motion(input, args->input_options.read_options());
    if (!clip) return report(clip.error());
    Clip result = std::move(*clip);
    if (!args->range.empty()) {
      const auto range = parse_frame_range(args->range, result.frames);
      if (!range) return report(range.error());
      auto cut = slice(result, range->first, range->second);
      if (!cut) return report(cut.error());
      result = std::move(*cut);
    }
    if (args->fps > 0) {
      auto resampled = resample(result, args->fps);
      if (!resampled) return report(resampled.error());
      result = std::move(*resampled);
    }
    if (args->rest != "as-is" || args->up != "y") {
      JointMapping mapping;
      auto loaded = args->input_options.load_mapping(mapping);
      if (!loaded) return report(loaded.error());
      auto expressed = re_express(result, *parse_rest_choice(args->rest), *parse_up_choice(args->up), *loaded);
      if (!expressed) return report(with_context(expressed.take_error(), "", input.string()));
      result = std::move(*expressed);
    }
    if (!args->unit.empty()) {
      // The BVH writer writes centimetres: lengths scaled so its numbers are in the unit.
      result = scaled_lengths(result, 0.01 / *parse_length_unit(args->unit));
    }
    if (const auto written = write_motion(result, args->output, *format); !written) {
      return report(written.error());
    }
    std::fprintf(stderr, "wrote %s: %d frames at %.6g fps, %zu joints\n", args->output.c_str(),
                 result.frames, result.fps, static_cast<std::size_t>(result.joint_count()));
    return 0;
  };
}

}  // namespace ps::cli
