// A clip as an assimp scene, written by assimp's exporter ("fbxa", "gltf2", "glb2"),
// and write_motion, which picks BVH or one of those. assimp writes to a path (a .gltf
// also writes its .bin beside it), so we export into a fresh temporary folder beside
// the target and rename each file into place: a reader never sees half a file.
#include <assimp/Exporter.hpp>

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "core/file.hpp"
#include "io/assimp_internal.hpp"
#include "io/bvh.hpp"
#include "io/motion_writer.hpp"

namespace ps {

namespace {

aiString ai_string(const std::string& text) {
  aiString out;
  out.Set(text);
  return out;
}

aiMatrix4x4 translation(const Vec3& v) {
  aiMatrix4x4 m;
  aiMatrix4x4::Translation(aiVector3D(static_cast<ai_real>(v.x()), static_cast<ai_real>(v.y()),
                                      static_cast<ai_real>(v.z())),
                           m);
  return m;
}

aiVector3D ai_vec(const Vec3& v) {
  return {static_cast<ai_real>(v.x()), static_cast<ai_real>(v.y()), static_cast<ai_real>(v.z())};
}

// The scene: a "Scene" node holding the skeleton's root, a node per joint at its rest
// offset (times `unit`: file units per metre), and one animation keyed every frame;
// key times in seconds when `seconds` (assimp's FBX exporter ignores mTicksPerSecond),
// else in frames.
std::unique_ptr<aiScene> clip_scene(const Clip& clip, double unit, bool seconds) {
  const Skeleton& skeleton = *clip.skeleton;
  const int count = skeleton.size();
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode("Scene");
  std::vector<aiNode*> nodes(static_cast<std::size_t>(count));
  std::vector<std::vector<aiNode*>> children(static_cast<std::size_t>(count));
  for (int j = 0; j < count; ++j) {
    auto* node = new aiNode(skeleton.joint_name(j));
    node->mTransformation = translation(skeleton.offset_m(j) * unit);
    if (skeleton.is_end_site(j)) {
      // assimp's exporters leave out a transform within 0.01 of the identity (its
      // IsIdentity), which loses an end site shorter than 1 cm. An end site's own
      // rotation moves nothing (it has no children; the reader ignores it), so a half
      // turn about Y keeps its offset in the file.
      node->mTransformation.a1 = -1;
      node->mTransformation.c3 = -1;
    }
    nodes[static_cast<std::size_t>(j)] = node;
    if (j > 0) children[static_cast<std::size_t>(skeleton.parent(j))].push_back(node);
  }
  for (int j = 0; j < count; ++j) {
    auto& kids = children[static_cast<std::size_t>(j)];
    if (kids.empty()) continue;
    nodes[static_cast<std::size_t>(j)]->addChildren(static_cast<unsigned>(kids.size()), kids.data());
  }
  scene->mRootNode->addChildren(1, &nodes[0]);

  std::vector<int> slot(static_cast<std::size_t>(count), -1);
  for (std::size_t i = 0; i < clip.translated_joints.size(); ++i) {
    slot[static_cast<std::size_t>(clip.translated_joints[i])] = static_cast<int>(i);
  }
  std::vector<int> animated;
  for (int j = 0; j < count; ++j) {
    if (!skeleton.is_end_site(j) || slot[static_cast<std::size_t>(j)] >= 0) animated.push_back(j);
  }
  auto* animation = new aiAnimation();
  animation->mName = ai_string(skeleton.name().empty() ? "motion" : skeleton.name());
  const double tick = seconds ? 1.0 / clip.fps : 1.0;
  animation->mTicksPerSecond = seconds ? 1.0 : clip.fps;
  animation->mDuration = (clip.frames > 1 ? clip.frames - 1 : 0) * tick;
  animation->mNumChannels = static_cast<unsigned>(animated.size());
  animation->mChannels = new aiNodeAnim*[animated.size()];
  const auto frames = static_cast<unsigned>(clip.frames);
  for (std::size_t c = 0; c < animated.size(); ++c) {
    const int j = animated[c];
    auto* channel = new aiNodeAnim();
    channel->mNodeName = ai_string(skeleton.joint_name(j));
    channel->mNumPositionKeys = frames;
    channel->mPositionKeys = new aiVectorKey[frames];
    channel->mNumRotationKeys = frames;
    channel->mRotationKeys = new aiQuatKey[frames];
    channel->mNumScalingKeys = 1;
    channel->mScalingKeys = new aiVectorKey[1];
    channel->mScalingKeys[0] = aiVectorKey(0.0, aiVector3D(1, 1, 1));
    const int s = slot[static_cast<std::size_t>(j)];
    for (unsigned f = 0; f < frames; ++f) {
      const Vec3 position =
          s >= 0 ? clip.frame_translations(static_cast<int>(f))[static_cast<std::size_t>(s)] : skeleton.offset_m(j);
      const Quat& q = clip.frame_rotations(static_cast<int>(f))[static_cast<std::size_t>(j)];
      channel->mPositionKeys[f] = aiVectorKey(f * tick, ai_vec(position * unit));
      channel->mRotationKeys[f] =
          aiQuatKey(f * tick, aiQuaternion(static_cast<ai_real>(q.w()), static_cast<ai_real>(q.x()),
                                    static_cast<ai_real>(q.y()), static_cast<ai_real>(q.z())));
    }
    animation->mChannels[c] = channel;
  }
  scene->mNumAnimations = 1;
  scene->mAnimations = new aiAnimation*[1]{animation};
  return scene;
}

// assimp 5.2's FBX exporter gives every animation stack (and the file's time span) a
// length of 1 s, and its importer drops the keys after that: write the clip's length.
// FBX times are in 1/46186158000 s.
Status fix_fbx_time_span(const std::filesystem::path& file, const Clip& clip) {
  auto text = read_file(file);
  if (!text) return text.take_error();
  const auto stop = static_cast<long long>(std::llround((clip.frames - 1) / clip.fps * 46186158000.0));
  std::string& out = *text;
  for (const std::string_view property : {"LocalStop", "ReferenceStop", "TimeSpanStop"}) {
    const std::string key = fmt::format("\"{}\", \"KTime\", \"Time\", \"\", ", property);
    for (std::size_t at = out.find(key); at != std::string::npos; at = out.find(key, at)) {
      at += key.size();
      std::size_t end = at;
      while (end < out.size() && out[end] >= '0' && out[end] <= '9') ++end;
      const std::string value = std::to_string(stop);
      out.replace(at, end - at, value);
      at += value.size();
    }
  }
  return write_file_atomic(file, out);
}

const char* assimp_id(MotionFormat format) {
  switch (format) {
    case MotionFormat::fbx: return "fbxa";
    case MotionFormat::gltf: return "gltf2";
    default: return "glb2";
  }
}

// A temporary folder beside `path`, unique to this process and call.
std::filesystem::path temporary_folder(const std::filesystem::path& path) {
  static std::atomic<int> counter{0};
  return path.parent_path() / fmt::format(".{}.tmp-{}-{}", path.filename().string(), ::getpid(), counter++);
}

Status write_assimp(const Clip& clip, const std::filesystem::path& path, MotionFormat format) {
  namespace fs = std::filesystem;
  // FBX lengths are centimetres by convention (assimp writes UnitScaleFactor 1).
  const double unit = format == MotionFormat::fbx ? 100.0 : 1.0;
  std::unique_ptr<aiScene> scene = clip_scene(clip, unit, format == MotionFormat::fbx);
  const fs::path folder = temporary_folder(path);
  std::error_code ec;
  fs::create_directory(folder, ec);
  if (ec) return file_error(ErrorKind::io, path.string(), "cannot create a temporary folder: {}", ec.message());
  const auto cleanup = [&folder] {
    std::error_code ignored;
    fs::remove_all(folder, ignored);
  };
  Assimp::Exporter exporter;
  const fs::path staged = folder / path.filename();
  aiReturn result = aiReturn_FAILURE;
  try {
    result = exporter.Export(scene.get(), assimp_id(format), staged.string());
  } catch (const std::exception& e) {
    cleanup();
    return file_error(ErrorKind::internal, path.string(), "assimp's exporter failed: {}", e.what());
  }
  if (result != aiReturn_SUCCESS) {
    const char* said = exporter.GetErrorString();
    cleanup();
    return file_error(ErrorKind::io, path.string(), "assimp's {} exporter failed: {}", assimp_id(format),
                      said != nullptr && *said != '\0' ? said : "no reason given");
  }
  if (format == MotionFormat::fbx) {
    if (auto fixed = fix_fbx_time_span(staged, clip); !fixed) {
      cleanup();
      return fixed.take_error();
    }
  }
  // The main file last, so that a .gltf never points at a missing .bin.
  std::vector<fs::path> files = written_files(path, format);
  std::reverse(files.begin(), files.end());
  for (const fs::path& target : files) {
    const fs::path from = folder / target.filename();
    if (!fs::exists(from, ec)) continue;
    fs::rename(from, target, ec);
    if (ec) {
      cleanup();
      return file_error(ErrorKind::io, target.string(), "cannot write: {}", ec.message());
    }
  }
  cleanup();
  return ok();
}

}  // namespace

std::optional<MotionFormat> parse_motion_format(std::string_view name) {
  if (name == "bvh") return MotionFormat::bvh;
  if (name == "fbx") return MotionFormat::fbx;
  if (name == "gltf") return MotionFormat::gltf;
  if (name == "glb") return MotionFormat::glb;
  return std::nullopt;
}

std::string_view format_name(MotionFormat format) {
  switch (format) {
    case MotionFormat::bvh: return "bvh";
    case MotionFormat::fbx: return "fbx";
    case MotionFormat::gltf: return "gltf";
    default: return "glb";
  }
}

std::string_view format_extension(MotionFormat format) {
  switch (format) {
    case MotionFormat::bvh: return ".bvh";
    case MotionFormat::fbx: return ".fbx";
    case MotionFormat::gltf: return ".gltf";
    default: return ".glb";
  }
}

std::vector<std::filesystem::path> written_files(const std::filesystem::path& path, MotionFormat format) {
  std::vector<std::filesystem::path> files{path};
  if (format == MotionFormat::gltf) files.push_back(std::filesystem::path(path).replace_extension(".bin"));
  return files;
}

Expected<std::string> format_motion(const Clip& clip, MotionFormat format) {
  if (format == MotionFormat::bvh) return format_bvh(clip);
  if (format == MotionFormat::gltf) {
    return make_error(ErrorKind::usage, "a .gltf comes with a .bin: download glb (one file) instead");
  }
  namespace fs = std::filesystem;
  const fs::path folder = temporary_folder(fs::temp_directory_path() / "puppetsearch-download");
  std::error_code ec;
  fs::create_directory(folder, ec);
  if (ec) return file_error(ErrorKind::io, folder.string(), "cannot create a temporary folder: {}", ec.message());
  const fs::path file = folder / fmt::format("motion{}", format_extension(format));
  auto written = write_motion(clip, file, format);
  Expected<std::string> bytes = written ? read_file(file) : Expected<std::string>(written.take_error());
  fs::remove_all(folder, ec);
  return bytes;
}

Status write_motion(const Clip& clip, const std::filesystem::path& path, MotionFormat format) {
  if (format == MotionFormat::bvh) return write_bvh(clip, path);
  if (auto valid = clip.validate(); !valid) return valid.take_error();
  if (clip.frames == 0) {
    return make_error(ErrorKind::usage, "cannot write {}: the clip has no frames", path.string());
  }
  return write_assimp(clip, path, format);
}

}  // namespace ps
