#include "app/import.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/file.hpp"
#include "core/hash.hpp"
#include "app/stored_skeleton.hpp"
#include "core/text.hpp"
#include "features/body_features.hpp"
#include "features/resample.hpp"
#include "features/velocity_histogram.hpp"
#include "io/asf_amc.hpp"
#include "io/assimp_reader.hpp"
#include "io/motion_file.hpp"
#include "puppet/standing_pose.hpp"

namespace ps {

namespace {

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool is_motion_file(const std::filesystem::path& path) {
  const auto ext = lower_extension(path);
  return ext == ".bvh" || ext == ".amc" || is_assimp_extension(ext);
}

// "14_06" -> "14"; names without a subject prefix use the skeleton's name.
std::string subject_of(const std::string& stem, const std::string& skeleton) {
  const auto cut = stem.find('_');
  if (cut != std::string::npos && cut > 0 &&
      std::all_of(stem.begin(), stem.begin() + static_cast<std::ptrdiff_t>(cut),
                  [](unsigned char c) { return std::isalnum(c) != 0; })) {
    return stem.substr(0, cut);
  }
  return skeleton;
}

// First index frame at or after source frame `frame` (index frame k is at k / index_fps).
int index_frame_at(int frame, double source_fps, double index_fps) {
  return static_cast<int>(std::ceil(frame * index_fps / source_fps - 1e-9));
}

}  // namespace

Expected<std::vector<std::filesystem::path>> find_motion_files(
    const std::vector<std::filesystem::path>& inputs) {
  std::set<std::filesystem::path> found;
  for (const auto& input : inputs) {
    std::error_code ec;
    if (std::filesystem::is_directory(input, ec)) {
      std::filesystem::recursive_directory_iterator it(
          input, std::filesystem::directory_options::skip_permission_denied, ec);
      if (ec) return file_error(ErrorKind::io, input.string(), "{}", ec.message());
      for (const auto& entry : it) {
        if (entry.is_regular_file(ec) && is_motion_file(entry.path())) {
          found.insert(std::filesystem::absolute(entry.path()).lexically_normal());
        }
      }
    } else if (std::filesystem::is_regular_file(input, ec)) {
      if (!is_motion_file(input)) {
        return file_error(ErrorKind::usage, input.string(),
                          "not a motion file (.bvh, .amc, .fbx, .gltf, .glb or .dae)");
      }
      found.insert(std::filesystem::absolute(input).lexically_normal());
    } else {
      return file_error(ErrorKind::io, input.string(), "no such file or folder");
    }
  }
  return std::vector<std::filesystem::path>(found.begin(), found.end());
}

Expected<std::string> motion_file_hash(const std::filesystem::path& file, const ReadOptions& read,
                                       const JointMapping* mapping) {
  auto bytes = read_file(split_animation_address(file).file);  // "FILE#N": FILE's bytes
  if (!bytes) return bytes.take_error();
  std::uint64_t hash = fnv1a(*bytes);
  if (lower_extension(file) == ".amc") {
    auto asf = read.asf_path ? Expected<std::filesystem::path>(*read.asf_path) : find_asf_for(file);
    if (!asf) return asf.take_error();
    auto skeleton = read_file(*asf);
    if (!skeleton) return skeleton.take_error();
    hash = fnv1a(*skeleton, hash ^ 0x9e3779b97f4a7c15ull);
  }
  // Another mapping, animation or BVH unit makes another clip or other features: the
  // file is imported again. Unset options leave the hash as the file's alone.
  if (mapping != nullptr && !mapping->empty()) hash = fnv1a(joint_mapping_json(*mapping), hash);
  if (read.animation) hash = fnv1a("animation=" + *read.animation, hash);
  if (read.bvh_unit_m && lower_extension(file) == ".bvh") hash = fnv1a(fmt::format("bvh_unit={:.17g}", *read.bvh_unit_m), hash);
  return hex64(hash);
}

namespace {

// Descriptions from the file given, else the take's own name (a glTF's "Walk"; not
// an exporter's default such as "Take 001" or "mixamo.com").
void describe_record(ClipRecord& record, const Descriptions& descriptions, const std::string& take_name) {
  std::vector<std::pair<double, double>> spans;
  for (const BehaviorData& b : record.behaviors) {
    spans.emplace_back(b.start_frame / record.clip.fps, b.end_frame / record.clip.fps);
  }
  ClipDescription described = describe_clip(descriptions, record.clip.path, spans);
  if (!described.found) {
    record.clip.description = take_description(take_name);
    return;
  }
  record.clip.description = std::move(described.clip);
  for (std::size_t i = 0; i < record.behaviors.size(); ++i) {
    record.behaviors[i].description = std::move(described.behaviors[i]);
  }
}

// The index's record of one clip read from `file` (stored under `path`).
Expected<ClipRecord> clip_record(const Clip& source, const std::filesystem::path& file, const std::string& path,
                                 const std::string& hash, const ImportSettings& settings,
                                 double feature_fps, const Descriptions& descriptions) {
  const Clip* clip = &source;
  auto extractor = FeatureExtractor::create(clip->skeleton, settings.mapping);
  if (!extractor) return with_context(extractor.take_error(), "", file.string());
  auto segments = segment_clip(*clip, settings.segmentation, settings.mapping);
  if (!segments) return segments.take_error();
  auto resampled = resample(*clip, feature_fps);
  if (!resampled) return resampled.take_error();
  const FeatureMatrix features = extractor->run(*resampled);

  ClipRecord record;
  const std::string stem = split_animation_address(file).file.stem().string();
  record.clip.path = path;
  record.clip.content_hash = hash;
  record.clip.format = clip->format;
  record.clip.fps = clip->fps;
  record.clip.frames = clip->frames;
  record.clip.skeleton = clip->skeleton->name();
  record.clip.subject = subject_of(stem, clip->skeleton->name());
  // The mapping goes with the skeleton, so every later path maps its joints the same way.
  record.skeleton_json = skeleton_json(*clip->skeleton, settings.mapping);
  // A rig whose rest pose does not stand keeps a standing pose from its motion for
  // retargeting (stored_skeleton.hpp); rigs that stand keep the JSON they had.
  auto torso_pose = torso_pose_for(*clip, settings.mapping);
  if (!torso_pose) return with_context(torso_pose.take_error(), "", file.string());
  if (!torso_pose->empty()) {
    record.skeleton_key = record.skeleton_json;
    record.skeleton_json = skeleton_json(*clip->skeleton, settings.mapping, *torso_pose);
  }
  const int rows = static_cast<int>(features.rows());
  for (const Segment& segment : *segments) {
    int first = std::min(index_frame_at(segment.start_frame, clip->fps, feature_fps), rows - 1);
    int last = std::min(index_frame_at(segment.end_frame, clip->fps, feature_fps), rows);
    if (last - first < 2) {  // keep at least two index frames so velocities exist
      last = std::min(rows, first + 2);
      first = std::max(0, last - 2);
    }
    BehaviorData behavior;
    behavior.start_frame = segment.start_frame;
    behavior.end_frame = segment.end_frame;
    behavior.features = features.middleRows(first, last - first);
    behavior.pca = fit_pca(behavior.features, kPcaComponentsStored);
    behavior.velocity_histogram = joint_velocity_histogram(behavior.features);
    record.behaviors.push_back(std::move(behavior));
  }
  describe_record(record, descriptions, clip->take_name);
  return record;
}

}  // namespace

Expected<std::vector<ClipRecord>> build_clip_records(const std::filesystem::path& file,
                                                     const ImportSettings& settings, double feature_fps,
                                                     const Descriptions& descriptions) {
  auto hash = motion_file_hash(file, settings.read, settings.mapping);
  if (!hash) return hash.take_error();
  auto clips = read_motion_clips(file, settings.read);
  if (!clips) return clips.take_error();
  std::vector<ClipRecord> records;
  for (const Clip& clip : *clips) {
    // One clip: stored under the file's path; several: under "FILE#N".
    const std::string path = clips->size() == 1 ? file.string() : clip.source;
    auto record = clip_record(clip, file, path, *hash, settings, feature_fps, descriptions);
    if (!record) return record.take_error();
    records.push_back(std::move(*record));
  }
  return records;
}

}  // namespace ps
