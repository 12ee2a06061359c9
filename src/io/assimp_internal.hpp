// Internal to the assimp reader and writer (src/io/assimp_*.cpp): the one place that
// includes assimp's headers, so that the rest of the program does not see them.
#pragma once

#include <assimp/scene.h>

#include <string>

#include "core/error.hpp"
#include "math/rotation.hpp"
#include "skeleton/clip.hpp"

namespace ps::assimp_detail {

// Column-vector 4x4 transforms (assimp's matrices are row-major with the same meaning).
using Mat4 = Eigen::Matrix4d;
Mat4 to_eigen(const aiMatrix4x4& m);

// The file's axes and units as a transform into metres and +Y up (FBX metadata; the
// identity for glTF and Collada, whose importers need none or apply it themselves).
Expected<Mat4> scene_conversion(const aiScene& scene, const std::string& format,
                                const std::string& file);

// Animation `animation` of `scene` as a clip (see assimp_reader.hpp).
Expected<Clip> scene_to_clip(const aiScene& scene, unsigned animation, const Mat4& conversion,
                             const std::string& file, const std::string& format);

}  // namespace ps::assimp_detail
