// The export use case: behaviours of the index, by id, out of their source clips as
// BVH (or FBX, glTF) files named after clip and span ("14_06_490-1070.bvh": the clip file's stem,
// the first source frame and the end frame, exclusive). `puppetsearch export` uses
// it; the web server's BVH download can too.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "index/index.hpp"
#include "io/motion_writer.hpp"
#include "io/read_options.hpp"
#include "skeleton/clip.hpp"

namespace ps {

struct ExportedBehavior {
  BehaviorEntry behavior;
  std::string file_name;  // export_file_name(behavior)
  Clip clip;              // its frames of the source clip, at the source's rate
};

// "<clip stem>_<start>-<end>.bvh" (or .fbx, .gltf, .glb), frames in source frames, end
// exclusive. Animation N of a file with several (clip path "FILE#N") is "<stem>-animN".
std::string export_file_name(const BehaviorEntry& behavior, MotionFormat format = MotionFormat::bvh);

// Each behaviour of `ids` (in that order, repeats dropped) cut from its source clip,
// each source read once. Fails before reading any file on an id the index does not
// hold (a usage error naming it), or on two behaviours that would get the same file
// name; a source file that is missing or unreadable is an error naming its path.
Expected<std::vector<ExportedBehavior>> export_behaviors(const Index& index,
                                                         const std::vector<std::int64_t>& ids,
                                                         const ReadOptions& read = {},
                                                         MotionFormat format = MotionFormat::bvh);

// Writes each as `dir`/file_name in `format` (io/motion_writer.hpp; each file
// atomically), creating `dir` if missing. Unless `overwrite`, an existing file (a
// .gltf's .bin too) is refused (a usage error naming it) before anything is written.
// Returns the paths written, in order.
Expected<std::vector<std::filesystem::path>> write_exported(const std::vector<ExportedBehavior>& exported,
                                                            const std::filesystem::path& dir,
                                                            bool overwrite,
                                                            MotionFormat format = MotionFormat::bvh);

}  // namespace ps
