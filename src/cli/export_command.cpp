// `puppetsearch export --db FILE ID... -o DIR [--format F]`: behaviours of the index as
// BVH, FBX or glTF files
// named after their clip and span (app/export.hpp).
#include <cstdio>
#include <memory>

#include "app/export.hpp"
#include "cli/commands.hpp"
#include "index/index.hpp"
#include "io/assimp_reader.hpp"
#include "io/motion_writer.hpp"

namespace ps::cli {

namespace {

struct ExportArgs {
  std::string db;
  std::vector<std::int64_t> ids;
  std::string out;
  bool force = false;
  std::string format = "bvh";
  InputOptions input;
};

}  // namespace

Run add_export_command(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  auto* command = app.add_subcommand(
      "export",
      "Write behaviours of the index as BVH (or, with --format, FBX or glTF) files, each "
      "named after its clip and span: 14_06_490-1070.bvh is clip 14_06, source frames 490 up "
      "to 1070 (exclusive), at the source's frame rate, in centimetres. Ids are those `puppetsearch behaviors` lists "
      "(and `query` shows in its id column). Every id is checked, and every source clip read, before "
      "anything is written; each file is written atomically. Prints one line per file.");
  command->add_option("--db", args->db, "index file")->required();
  command->add_option("ID", args->ids, "behaviour ids, as `puppetsearch behaviors --db FILE` lists them (`query --json` prints them too)")
      ->required()
      ->check(CLI::NonNegativeNumber);
  command->add_option("-o,--out", args->out, "folder to write into (created if missing)")->required();
  command->add_option("--format", args->format,
                      "bvh (default), fbx (ASCII FBX 7.4, centimetres, Y up), gltf (with a .bin "
                      "beside it) or glb (binary glTF); glTF is metres, Y up")
      ->check(CLI::IsMember({"bvh", "fbx", "gltf", "glb"}));
  command->add_flag("--force", args->force,
                    "overwrite files that exist already (without it, an existing file is refused "
                    "with exit status 2 and nothing is written)");
  // How the sources are read: as `import` read them (--map does not matter here).
  command->add_option("--asf", args->input.asf,
                      "ASF skeleton for .amc sources, if import was given one (default: the .asf "
                      "beside each AMC)");
  command->add_option("--bvh-unit", args->input.bvh_unit_m,
                      "metres per BVH length unit of .bvh sources, if import was given one "
                      "(default: guessed as import does)")
      ->check(CLI::PositiveNumber);
  return [args] {
    auto index = Index::open(args->db, false);
    if (!index) return report(index.error());
    const MotionFormat format = parse_motion_format(args->format).value_or(MotionFormat::bvh);
    auto exported = export_behaviors(*index, args->ids, args->input.read_options(), format);
    if (!exported) return report(exported.error());
    // Even with --force, never over an indexed source clip (another clip may carry an
    // exported file's name) or the index itself.
    auto clips = index->clips();
    if (!clips) return report(clips.error());
    for (const auto& e : *exported) {
      for (const auto& path : written_files(std::filesystem::path(args->out) / e.file_name, format)) {
        if (!std::filesystem::exists(path)) continue;
        for (const auto& clip : *clips) {
          const auto source = split_animation_address(clip.path).file;
          if (auto refused = refuse_overwriting_input(path, source); !refused) return report(refused.error());
        }
        if (auto refused = refuse_overwriting_input(path, args->db); !refused) return report(refused.error());
      }
    }
    auto written = write_exported(*exported, args->out, args->force, format);
    if (!written) return report(written.error());
    for (std::size_t i = 0; i < written->size(); ++i) {
      const auto& e = (*exported)[i];
      std::printf("wrote %s: behaviour %lld, %d frames at %.6g fps\n", (*written)[i].string().c_str(),
                  static_cast<long long>(e.behavior.id), e.clip.frames, e.clip.fps);
    }
    return 0;
  };
}

}  // namespace ps::cli
