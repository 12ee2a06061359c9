// Reading any supported motion file by its extension.
#pragma once

#include <filesystem>
#include <vector>

#include "core/error.hpp"
#include "io/read_options.hpp"
#include "skeleton/clip.hpp"

namespace ps {

// .bvh, .amc, .fbx, .gltf, .glb or .dae (case-insensitive; "FILE#N" is animation N
// of an FBX, glTF or Collada file); anything else is an unsupported-format error.
Expected<Clip> read_motion(const std::filesystem::path& path, const ReadOptions& options = {});

// What import indexes of a file: every animation of an FBX, glTF or Collada file
// that neither the path ("FILE#N") nor options.animation picks one of (sources
// "FILE#N" when there are several); else the one clip read_motion reads.
Expected<std::vector<Clip>> read_motion_clips(const std::filesystem::path& path,
                                              const ReadOptions& options = {});

}  // namespace ps
