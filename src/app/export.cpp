#include "app/export.hpp"

#include <algorithm>
#include <map>
#include <set>
#include <unordered_map>

#include <fmt/format.h>

#include "io/assimp_reader.hpp"
#include "io/bvh.hpp"
#include "io/motion_file.hpp"

namespace ps {

std::string export_file_name(const BehaviorEntry& behavior, MotionFormat format) {
  const AnimationAddress address = split_animation_address(behavior.clip);
  std::string stem = address.file.stem().string();
  if (address.animation) stem += fmt::format("-anim{}", *address.animation);
  return fmt::format("{}_{}-{}{}", stem, behavior.start_frame, behavior.end_frame, format_extension(format));
}

Expected<std::vector<ExportedBehavior>> export_behaviors(const Index& index,
                                                         const std::vector<std::int64_t>& ids,
                                                         const ReadOptions& read, MotionFormat format) {
  auto all = index.behaviors();
  if (!all) return all.take_error();
  std::unordered_map<std::int64_t, const BehaviorEntry*> by_id;
  for (const auto& b : *all) by_id.emplace(b.id, &b);

  // Every id and file name is checked before any file is read.
  std::vector<const BehaviorEntry*> chosen;
  std::set<std::int64_t> seen;
  std::map<std::string, std::int64_t> names;
  for (const std::int64_t id : ids) {
    if (!seen.insert(id).second) continue;
    const auto it = by_id.find(id);
    if (it == by_id.end()) {
      return make_error(ErrorKind::usage,
                        "no behaviour with id {} in {} (`puppetsearch behaviors --db FILE` lists them)", id,
                        index.path().string());
    }
    const std::string name = export_file_name(*it->second, format);
    if (const auto [at, added] = names.emplace(name, id); !added) {
      return make_error(ErrorKind::usage,
                        "behaviours {} and {} would both be written as {} (clips of the same name in "
                        "different folders); export them into different folders",
                        at->second, id, name);
    }
    chosen.push_back(it->second);
  }

  std::vector<ExportedBehavior> out;
  out.reserve(chosen.size());
  std::map<std::string, Clip> sources;  // each source read once
  for (const BehaviorEntry* b : chosen) {
    auto source = sources.find(b->clip);
    if (source == sources.end()) {
      auto clip = read_motion(b->clip, read);
      if (!clip) return with_context(clip.take_error(), fmt::format("behaviour {}", b->id), b->clip);
      source = sources.emplace(b->clip, std::move(*clip)).first;
    }
    const Clip& clip = source->second;
    if (b->start_frame < 0 || b->start_frame >= b->end_frame || b->end_frame > clip.frames) {
      return file_error(ErrorKind::bad_input, b->clip,
                        "behaviour {} spans frames {}:{} but the file has {} frames (it changed since "
                        "the import; import it again)",
                        b->id, b->start_frame, b->end_frame, clip.frames);
    }
    auto cut = slice(clip, b->start_frame, b->end_frame);
    if (!cut) return with_context(cut.take_error(), fmt::format("behaviour {}", b->id), b->clip);
    out.push_back(ExportedBehavior{*b, export_file_name(*b, format), std::move(*cut)});
  }
  return out;
}

Expected<std::vector<std::filesystem::path>> write_exported(const std::vector<ExportedBehavior>& exported,
                                                            const std::filesystem::path& dir,
                                                            bool overwrite, MotionFormat format) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    return file_error(ErrorKind::io, dir.string(), "exists and is not a folder");
  }
  if (!overwrite) {
    for (const auto& e : exported) {
      for (const fs::path& path : written_files(dir / e.file_name, format)) {
        if (fs::exists(path, ec)) {
          return file_error(ErrorKind::usage, path.string(),
                            "exists already (nothing was written; --force overwrites)");
        }
      }
    }
  }
  fs::create_directories(dir, ec);
  if (ec) return file_error(ErrorKind::io, dir.string(), "cannot create the folder: {}", ec.message());
  std::vector<fs::path> written;
  for (const auto& e : exported) {
    const fs::path path = dir / e.file_name;
    if (auto status = write_motion(e.clip, path, format); !status) return status.take_error();
    written.push_back(path);
  }
  return written;
}

}  // namespace ps
