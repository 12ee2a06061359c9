// FBX, glTF and Collada through assimp's importer: the file (or bytes) to a scene, the
// file's axes and units to a conversion, the chosen animation to a clip
// (assimp_clip.cpp). assimp reports failures as a message, which we pass on with the
// file's name; it catches its own exceptions, and we catch any that get out.
#include "io/assimp_reader.hpp"

#include <assimp/BaseImporter.h>
#include <assimp/Importer.hpp>
#include <assimp/importerdesc.h>
#include <assimp/config.h>
#include <assimp/metadata.h>

#include <algorithm>
#include <cctype>
#include <cmath>

#include "core/isolated.hpp"
#include "core/text.hpp"
#include "io/assimp_internal.hpp"
#include "io/clip_transfer.hpp"

#include <stdexcept>

// Debian's libassimp 5.2 is built with its assertions on: a failed ai_assert, which
// malformed input can reach (a Collada <float_array> whose count does not match its
// numbers), calls Assimp::aiAssertViolation, and the library's own version aborts the
// process. This definition takes its place (the program's symbol wins over the shared
// library's) and throws instead, which assimp's importer, or read_assimp, catches as a
// failed import with the check in its message.
namespace Assimp {
void aiAssertViolation(const char* expression, const char* file, int line);
void aiAssertViolation(const char* expression, const char* file, int line) {
  throw std::runtime_error(fmt::format("assimp's internal check '{}' failed ({}:{})",
                                       expression != nullptr ? expression : "?",
                                       file != nullptr ? file : "?", line));
}
}  // namespace Assimp

namespace ps {

namespace {

using namespace assimp_detail;

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// clip.format: "fbx", "gltf" (both .gltf and .glb) or "collada".
std::string format_of(const std::string& lower_ext) {
  if (lower_ext == ".fbx") return "fbx";
  if (lower_ext == ".dae") return "collada";
  return "gltf";
}

// Only the importers for the file's own format: given bytes its importer rejects,
// assimp would otherwise try each of its ~40 importers in turn, and some of them read
// past the end of a small buffer (fuzz_assimp found one). Unregistered importers are
// ours to delete.
void keep_importers_for(Assimp::Importer& importer, const std::string& lower_ext) {
  const std::string wanted = lower_ext.empty() ? "" : lower_ext.substr(1);
  for (std::size_t i = importer.GetImporterCount(); i-- > 0;) {
    Assimp::BaseImporter* candidate = importer.GetImporter(i);
    const aiImporterDesc* info = candidate != nullptr ? candidate->GetInfo() : nullptr;
    bool keep = false;
    if (info != nullptr && info->mFileExtensions != nullptr) {
      const std::string extensions = std::string(" ") + info->mFileExtensions + " ";
      keep = extensions.find(" " + wanted + " ") != std::string::npos;
    }
    if (!keep && importer.UnregisterLoader(candidate) == aiReturn_SUCCESS) delete candidate;
  }
}

void configure(Assimp::Importer& importer, const std::string& lower_ext) {
  keep_importers_for(importer, lower_ext);
  // One node per FBX model: its pivots and pre/post rotations folded in, rather than
  // chains of "$AssimpFbx$" helper nodes between the bones.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_TEXTURES, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_MATERIALS, false);
}

Error import_failed(const Assimp::Importer& importer, const std::string& file, const std::string& format) {
  const char* said = importer.GetErrorString();
  return file_error(ErrorKind::bad_input, file, "not a readable {} file: assimp says: {}", format,
                    said != nullptr && *said != '\0' ? valid_utf8(said) : "no scene");
}

// Which animation: options.animation (a name, else a number), else the address's number.
Expected<unsigned> choose_animation(const aiScene& scene, const std::string& file,
                                    const ReadOptions& options, std::optional<int> addressed) {
  const unsigned count = scene.mAnimations != nullptr ? scene.mNumAnimations : 0;
  if (count == 0) {
    return file_error(ErrorKind::bad_input, file,
                      "no animation in the file ({} nodes{}): nothing to read as motion",
                      scene.mRootNode != nullptr ? scene.mRootNode->mNumChildren + 1 : 0,
                      scene.mNumMeshes > 0 ? fmt::format(", {} meshes", scene.mNumMeshes) : "");
  }
  long long wanted = addressed.value_or(0);
  if (options.animation) {
    const std::string& name = *options.animation;
    for (unsigned a = 0; a < count; ++a) {
      if (scene.mAnimations[a] != nullptr && name == scene.mAnimations[a]->mName.C_Str()) return a;
    }
    const bool number = !name.empty() && name.size() < 10 &&
                        std::all_of(name.begin(), name.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
    if (!number) {
      std::string names;
      for (unsigned a = 0; a < count && a < 20; ++a) {
        if (scene.mAnimations[a] == nullptr) continue;
        names += fmt::format("{}{}", names.empty() ? "" : ", ", ps::quoted(valid_utf8(scene.mAnimations[a]->mName.C_Str())));
      }
      return file_error(ErrorKind::usage, file, "no animation named {} (it has {})", ps::quoted(name), names);
    }
    wanted = std::stoll(name);
  }
  if (wanted < 0 || wanted >= count) {
    return file_error(ErrorKind::usage, file, "no animation {} (it has {}, numbered from 0)", wanted, count);
  }
  return static_cast<unsigned>(wanted);
}

double metadata_number(const aiMetadata* meta, const char* key, double fallback) {
  if (meta == nullptr) return fallback;
  for (unsigned i = 0; i < meta->mNumProperties; ++i) {
    if (meta->mKeys == nullptr || meta->mValues == nullptr || meta->mKeys[i] != aiString(key)) continue;
    const aiMetadataEntry& entry = meta->mValues[i];
    if (entry.mData == nullptr) return fallback;
    switch (entry.mType) {
      case AI_BOOL: return *static_cast<const bool*>(entry.mData) ? 1 : 0;
      case AI_INT32: return *static_cast<const std::int32_t*>(entry.mData);
      case AI_UINT64: return static_cast<double>(*static_cast<const std::uint64_t*>(entry.mData));
      case AI_FLOAT: return static_cast<double>(*static_cast<const float*>(entry.mData));
      case AI_DOUBLE: return *static_cast<const double*>(entry.mData);
      default: return fallback;
    }
  }
  return fallback;
}

Expected<Clip> clip_of_scene(const aiScene* scene, const Assimp::Importer& importer, const std::string& file,
                             const std::string& format, const ReadOptions& options,
                             std::optional<int> addressed) {
  if (scene == nullptr) return import_failed(importer, file, format);
  auto animation = choose_animation(*scene, file, options, addressed);
  if (!animation) return animation.take_error();
  auto conversion = scene_conversion(*scene, format, file);
  if (!conversion) return conversion.take_error();
  return scene_to_clip(*scene, *animation, *conversion, file, format);
}

}  // namespace

namespace assimp_detail {

Expected<Mat4> scene_conversion(const aiScene& scene, const std::string& format, const std::string& file) {
  Mat4 out = Mat4::Identity();
  if (format != "fbx") return out;
  // FBX: lengths in UnitScaleFactor centimetres; the file's coord (right), up and
  // front axes each one of +-X, +-Y, +-Z. Ours: +X, +Y, +Z, metres.
  const aiMetadata* meta = scene.mMetaData;
  const double unit_m = metadata_number(meta, "UnitScaleFactor", 1.0) * 0.01;
  if (!(unit_m > 0) || !std::isfinite(unit_m)) {
    return file_error(ErrorKind::bad_input, file, "FBX UnitScaleFactor {} is not a positive number",
                      unit_m * 100);
  }
  const char* keys[3][2] = {{"CoordAxis", "CoordAxisSign"}, {"UpAxis", "UpAxisSign"}, {"FrontAxis", "FrontAxisSign"}};
  const double defaults[3] = {0, 1, 2};
  Mat3 axes = Mat3::Zero();
  for (int row = 0; row < 3; ++row) {
    const double axis = metadata_number(meta, keys[row][0], defaults[row]);
    const double sign = metadata_number(meta, keys[row][1], 1.0);
    if (axis != 0 && axis != 1 && axis != 2) {
      return file_error(ErrorKind::bad_input, file, "FBX {} {} is not 0, 1 or 2", keys[row][0], axis);
    }
    axes(row, static_cast<int>(axis)) = sign < 0 ? -1.0 : 1.0;
  }
  if (std::abs(axes.determinant()) != 1.0) {
    return file_error(ErrorKind::bad_input, file, "FBX CoordAxis, UpAxis and FrontAxis name the same axis twice");
  }
  out.topLeftCorner<3, 3>() = unit_m * axes;
  return out;
}

}  // namespace assimp_detail

bool is_assimp_extension(std::string_view lower_ext) {
  return lower_ext == ".fbx" || lower_ext == ".gltf" || lower_ext == ".glb" || lower_ext == ".dae";
}

AnimationAddress split_animation_address(const std::filesystem::path& path) {
  const std::string text = path.string();
  const auto hash = text.rfind('#');
  if (hash == std::string::npos || hash + 1 >= text.size() || text.size() - hash > 9) return {path, {}};
  const std::string digits = text.substr(hash + 1);
  if (!std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c) != 0; })) {
    return {path, {}};
  }
  const std::filesystem::path file = text.substr(0, hash);
  if (!is_assimp_extension(lower_extension(file))) return {path, {}};
  return {file, std::stoi(digits)};
}

std::filesystem::path animation_address(const std::filesystem::path& file, int animation) {
  return file.string() + "#" + std::to_string(animation);
}

namespace {

// In this process: what the public functions below run in a child process.
Expected<int> count_animations_here(const std::filesystem::path& file) {
  try {
    Assimp::Importer importer;
    configure(importer, lower_extension(file));
    const aiScene* scene = importer.ReadFile(file.string(), 0);
    if (scene == nullptr) return import_failed(importer, file.string(), format_of(lower_extension(file)));
    return static_cast<int>(scene->mAnimations != nullptr ? scene->mNumAnimations : 0);
  } catch (const std::exception& e) {
    return file_error(ErrorKind::bad_input, file.string(), "assimp failed: {}", e.what());
  }
}

Expected<Clip> read_assimp_here(const std::filesystem::path& path, const ReadOptions& options) {
  const AnimationAddress address = split_animation_address(path);
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(address.file, ec)) {
    return file_error(ErrorKind::io, address.file.string(), "no such file");
  }
  const std::string format = format_of(lower_extension(address.file));
  try {
    Assimp::Importer importer;
    configure(importer, lower_extension(address.file));
    const aiScene* scene = importer.ReadFile(address.file.string(), 0);
    return clip_of_scene(scene, importer, file, format, options, address.animation);
  } catch (const std::exception& e) {
    return file_error(ErrorKind::bad_input, file, "assimp failed: {}", e.what());
  }
}

Expected<std::vector<Clip>> read_assimp_animations_here(const std::filesystem::path& file,
                                                        const ReadOptions& options) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) return file_error(ErrorKind::io, file.string(), "no such file");
  const std::string format = format_of(lower_extension(file));
  try {
    Assimp::Importer importer;
    configure(importer, lower_extension(file));
    const aiScene* scene = importer.ReadFile(file.string(), 0);
    const unsigned count = scene != nullptr && scene->mAnimations != nullptr ? scene->mNumAnimations : 0;
    if (count <= 1) {
      auto clip = clip_of_scene(scene, importer, file.string(), format, options, std::nullopt);
      if (!clip) return clip.take_error();
      return std::vector<Clip>{std::move(*clip)};
    }
    auto conversion = scene_conversion(*scene, format, file.string());
    if (!conversion) return conversion.take_error();
    std::vector<Clip> clips;
    for (unsigned a = 0; a < count; ++a) {
      const std::string address = animation_address(file, static_cast<int>(a)).string();
      auto clip = scene_to_clip(*scene, a, *conversion, address, format);
      if (!clip) return clip.take_error();
      clips.push_back(std::move(*clip));
    }
    return clips;
  } catch (const std::exception& e) {
    return file_error(ErrorKind::bad_input, file.string(), "assimp failed: {}", e.what());
  }
}

}  // namespace

// Files are read in a child process (core/isolated.hpp): Debian's assimp 5.2 crashes
// on some malformed glTF files (fuzz_assimp finds them within a minute), and a crash
// must cost one file, not the import or the server reading it.
Expected<int> count_animations(const std::filesystem::path& file) {
  auto bytes = run_isolated(
      [&] {
        const auto count = count_animations_here(file);
        return count ? "#" + std::to_string(*count) : encode_clips(count.error());
      },
      file.string());
  if (!bytes) return bytes.take_error();
  if (!bytes->empty() && bytes->front() == '#') return std::stoi(bytes->substr(1));
  auto decoded = decode_clips(*bytes, file.string());
  if (!decoded) return decoded.take_error();
  return make_error(ErrorKind::internal, "{}: counting animations gave no count", file.string());
}

Expected<std::vector<Clip>> read_assimp_animations(const std::filesystem::path& file,
                                                   const ReadOptions& options) {
  auto bytes = run_isolated([&] { return encode_clips(read_assimp_animations_here(file, options)); },
                            file.string());
  if (!bytes) return bytes.take_error();
  return decode_clips(*bytes, file.string());
}

Expected<Clip> read_assimp(const std::filesystem::path& path, const ReadOptions& options) {
  auto bytes = run_isolated(
      [&] {
        auto clip = read_assimp_here(path, options);
        if (!clip) return encode_clips(clip.error());
        std::vector<Clip> one;
        one.push_back(std::move(*clip));
        return encode_clips(one);
      },
      path.string());
  if (!bytes) return bytes.take_error();
  auto clips = decode_clips(*bytes, path.string());
  if (!clips) return clips.take_error();
  if (clips->size() != 1) return make_error(ErrorKind::internal, "{}: the reader gave no clip", path.string());
  return std::move(clips->front());
}

// In this process, for the fuzz target: it is there to find the crashes.
Expected<Clip> parse_assimp(std::string_view bytes, const std::string& file_name, const ReadOptions& options) {
  const std::string ext = lower_extension(file_name);
  const std::string format = format_of(ext);
  if (bytes.empty()) return file_error(ErrorKind::bad_input, file_name, "empty file: not a {} file", format);
  try {
    Assimp::Importer importer;
    configure(importer, ext);
    const std::string hint = ext.empty() ? "" : ext.substr(1);
    const aiScene* scene = importer.ReadFileFromMemory(bytes.data(), bytes.size(), 0, hint.c_str());
    return clip_of_scene(scene, importer, file_name, format, options, std::nullopt);
  } catch (const std::exception& e) {
    return file_error(ErrorKind::bad_input, file_name, "assimp failed: {}", e.what());
  }
}

}  // namespace ps
