#include "io/motion_file.hpp"

#include <algorithm>
#include <cctype>

#include "io/asf_amc.hpp"
#include "io/assimp_reader.hpp"
#include "io/bvh.hpp"

namespace ps {

Expected<Clip> read_motion(const std::filesystem::path& path, const ReadOptions& options) {
  // "FILE.glb#2": animation 2 of FILE.glb (how import stores files with several).
  std::string ext = split_animation_address(path).file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".bvh") return read_bvh(path, options);
  if (ext == ".amc") return read_asf_amc(path, options);
  if (is_assimp_extension(ext)) return read_assimp(path, options);
  return file_error(ErrorKind::unsupported, path.string(),
                    "unknown motion format '{}' (expected .bvh, .amc, .fbx, .gltf, .glb or .dae)", ext);
}

Expected<std::vector<Clip>> read_motion_clips(const std::filesystem::path& path,
                                              const ReadOptions& options) {
  const AnimationAddress address = split_animation_address(path);
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (is_assimp_extension(ext) && !address.animation && !options.animation) {
    return read_assimp_animations(path, options);
  }
  auto clip = read_motion(path, options);
  if (!clip) return clip.take_error();
  return std::vector<Clip>{std::move(*clip)};
}

}  // namespace ps
