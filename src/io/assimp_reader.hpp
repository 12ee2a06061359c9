// FBX, glTF 2.0 (.gltf, .glb) and Collada (.dae) through assimp.
//
// The skeleton is the node hierarchy from the animated root down: the deepest node
// that is an ancestor of (or is) every node the animation moves; a rig's armature
// node without a channel of its own can be that root. Leaf nodes without a channel
// are end sites; mesh-only nodes are left out. The animation is sampled at a uniform
// rate: the file's own when every key lies on one uniform step (snapped to a whole
// fps when within 0.1%), else 30 fps. Positions are interpolated linearly, rotations
// by slerp; node scale is taken as uniform and static. Lengths come out in metres and
// +Y up: FBX's UnitScaleFactor and Up/Front/CoordAxis metadata are applied; glTF is
// metres and Y-up already; assimp applies Collada's <unit> and <up_axis> to the
// scene's root node, whose transform (like every node above the skeleton's root) is
// applied to the root. Details: docs/formats.md.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "io/read_options.hpp"
#include "skeleton/clip.hpp"

namespace ps {

// ".fbx", ".gltf", ".glb", ".dae" (lower case, as lower_extension gives them).
bool is_assimp_extension(std::string_view lower_ext);

// A clip address "FILE#N" (N digits, FILE with an assimp extension) split into the file
// and the animation number; any other path comes back whole with no number.
struct AnimationAddress {
  std::filesystem::path file;
  std::optional<int> animation;
};
AnimationAddress split_animation_address(const std::filesystem::path& path);
// "FILE#N".
std::filesystem::path animation_address(const std::filesystem::path& file, int animation);

// The number of animations in the file (0 is not an error here).
Expected<int> count_animations(const std::filesystem::path& file);

// The animation that options.animation or the path's "#N" names (else the first).
Expected<Clip> read_assimp(const std::filesystem::path& path, const ReadOptions& options = {});
// Every animation of the file, one import: each clip's source is "FILE#N" when there
// are several, else FILE (import indexes each as its own clip).
Expected<std::vector<Clip>> read_assimp_animations(const std::filesystem::path& file,
                                                   const ReadOptions& options = {});
// The same from bytes in memory; `file_name` names them in errors and its extension
// tells assimp the format.
Expected<Clip> parse_assimp(std::string_view bytes, const std::string& file_name,
                            const ReadOptions& options = {});

}  // namespace ps
