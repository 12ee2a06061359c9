// Reading any supported motion file by its extension.
#pragma once

#include <filesystem>

#include "core/error.hpp"
#include "io/read_options.hpp"
#include "skeleton/clip.hpp"

namespace ps {

// .bvh, .amc, .fbx, .gltf, .glb or .dae (case-insensitive; "FILE#N" is animation N
// of an FBX, glTF or Collada file); anything else is an unsupported-format error.
Expected<Clip> read_motion(const std::filesystem::path& path, const ReadOptions& options = {});

}  // namespace ps
