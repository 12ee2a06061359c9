// Writing a clip as BVH, FBX or glTF 2.0 (export --format, the web page's download).
// FBX and glTF go through assimp's exporter (assimp_writer.cpp): one node per joint at
// its rest offset, one animation with a key per frame for every joint that is not an
// end site (position, rotation, unit scale). glTF is metres, Y-up; FBX is ASCII FBX
// 7.4 in centimetres, Y-up (assimp 5.2's binary FBX export does not read back in
// assimp, so we cannot check it; docs/formats.md).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "skeleton/clip.hpp"

namespace ps {

enum class MotionFormat { bvh, fbx, gltf, glb };

// "bvh", "fbx", "gltf", "glb" (lower case); anything else: nullopt.
std::optional<MotionFormat> parse_motion_format(std::string_view name);
std::string_view format_name(MotionFormat format);
std::string_view format_extension(MotionFormat format);  // ".bvh", ".fbx", ".gltf", ".glb"

// Writes atomically: each file is written under a temporary name and renamed into
// place. A .gltf comes with its buffer, <stem>.bin, beside it (renamed first).
Status write_motion(const Clip& clip, const std::filesystem::path& path, MotionFormat format);

// The file's bytes, for a download: BVH text, or FBX or GLB written through a
// temporary folder. glTF (.gltf) is two files, so it is a usage error here (use glb).
Expected<std::string> format_motion(const Clip& clip, MotionFormat format);

// The files write_motion writes for `path` (the .gltf's .bin too), to check for
// existing files before writing.
std::vector<std::filesystem::path> written_files(const std::filesystem::path& path, MotionFormat format);

}  // namespace ps
