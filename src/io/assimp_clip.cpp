// An assimp scene's animation as a clip: picks the skeleton's root (the deepest common
// ancestor of the animated nodes), keeps the nodes below it, finds the sampling rate
// from the key times and samples every channel into the clip's arrays.
#include <algorithm>
#include <tuple>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

#include "core/text.hpp"
#include "io/assimp_internal.hpp"
#include "io/bvh.hpp"

namespace ps::assimp_detail {

namespace {

// When the keys are not on one uniform step.
constexpr double kFallbackFps = 30.0;
// Sampling limits, as resampling's (docs/limits.md): frames, and frames x joints.
constexpr long long kMaxFrames = 1'000'000;
constexpr long long kMaxSamples = 1LL << 23;
// A joint whose sampled position strays this far from its rest offset is translated.
constexpr double kTranslatedTolerance_m = 1e-6;

struct Node {
  const aiNode* node = nullptr;
  int parent = -1;  // index into the traversal's nodes
  int depth = 0;
};

// Every node of the scene, parents first, iteratively (hostile files nest deeply).
Expected<std::vector<Node>> all_nodes(const aiScene& scene, const std::string& file) {
  std::vector<Node> nodes;
  if (scene.mRootNode == nullptr) return file_error(ErrorKind::bad_input, file, "the scene has no nodes");
  std::vector<Node> stack{{scene.mRootNode, -1, 0}};
  while (!stack.empty()) {
    Node current = stack.back();
    stack.pop_back();
    if (current.depth > kMaxSkeletonDepth + 64) {
      return file_error(ErrorKind::bad_input, file, "nodes nested deeper than {} levels",
                        kMaxSkeletonDepth + 64);
    }
    nodes.push_back(current);
    const int index = static_cast<int>(nodes.size()) - 1;
    const aiNode* n = current.node;
    if (n->mChildren == nullptr) continue;
    for (unsigned c = n->mNumChildren; c-- > 0;) {  // reversed: children pop in order
      if (n->mChildren[c] != nullptr) stack.push_back({n->mChildren[c], index, current.depth + 1});
    }
  }
  return nodes;
}

std::string node_name(const aiNode& node) { return std::string(node.mName.C_Str(), node.mName.length); }

// Key times in seconds (assimp's ticks; 0 ticks per second means unknown: assimp's 25).
double ticks_per_second(const aiAnimation& animation) {
  return animation.mTicksPerSecond > 0 && std::isfinite(animation.mTicksPerSecond)
             ? animation.mTicksPerSecond
             : 25.0;
}

struct Timing {
  double start_s = 0;
  double fps = kFallbackFps;
  long long frames = 1;
};

// The file's own rate when every key lies on one uniform step, else kFallbackFps.
Expected<Timing> sampling(std::vector<double> times, const std::string& file) {
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end(),
                          [](double a, double b) { return std::abs(a - b) < 1e-9; }),
              times.end());
  Timing timing;
  if (times.empty()) return timing;
  timing.start_s = times.front();
  const double duration = times.back() - times.front();
  if (times.size() >= 2) {
    double step = INFINITY;
    for (std::size_t i = 1; i < times.size(); ++i) step = std::min(step, times[i] - times[i - 1]);
    // The span over its whole number of steps: a float key time's rounding (Blender's
    // Collada writes 120 fps as 8.3327 ms steps) must not add up along the keys.
    if (const double steps = std::round(duration / step); steps >= 1.0) step = duration / steps;
    const bool uniform = std::all_of(times.begin(), times.end(), [&](double t) {
      const double k = (t - timing.start_s) / step;
      return std::abs(k - std::round(k)) < 0.02;
    });
    if (uniform && frame_rate_in_range(1.0 / step)) {
      timing.fps = 1.0 / step;
      // Float key times (glTF) make 120 fps come out as 119.9997.
      if (const double whole = std::round(timing.fps); std::abs(timing.fps - whole) <= 1e-3 * whole) {
        timing.fps = whole;
      }
    }
  }
  const double frames = std::round(duration * timing.fps) + 1;
  if (!(frames <= static_cast<double>(kMaxFrames))) {
    return file_error(ErrorKind::bad_input, file,
                      "the animation lasts {:.6g} s: more than {} frames at {:.6g} fps", duration,
                      kMaxFrames, timing.fps);
  }
  timing.frames = static_cast<long long>(frames);
  return timing;
}

Vec3 to_vec(const aiVector3D& v) { return {v.x, v.y, v.z}; }
Quat to_quat(const aiQuaternion& q) { return Quat(q.w, q.x, q.y, q.z); }

// The keys either side of time t (seconds) and how far t lies between them, clamped
// at the ends (then both keys are the end one).
template <typename Key>
std::tuple<const Key*, const Key*, double> bracket(const Key* keys, unsigned n, double tps, double t) {
  const Key* later = std::upper_bound(keys, keys + n, t, [tps](double time, const Key& key) {
    return time < key.mTime / tps;
  });
  if (later == keys) return {keys, keys, 0.0};
  if (later == keys + n) return {keys + n - 1, keys + n - 1, 0.0};
  const Key* a = later - 1;
  const double span = (later->mTime - a->mTime) / tps;
  return {a, later, span > 0 ? std::clamp((t - a->mTime / tps) / span, 0.0, 1.0) : 0.0};
}

// Linear interpolation of position keys.
Vec3 sample_position(const aiNodeAnim& channel, double tps, double t) {
  const auto [a, b, u] = bracket(channel.mPositionKeys, channel.mNumPositionKeys, tps, t);
  return to_vec(a->mValue) * (1 - u) + to_vec(b->mValue) * u;
}

// Slerp of rotation keys.
Quat sample_rotation(const aiNodeAnim& channel, double tps, double t) {
  const auto [a, b, u] = bracket(channel.mRotationKeys, channel.mNumRotationKeys, tps, t);
  return to_quat(a->mValue).normalized().slerp(u, to_quat(b->mValue).normalized());
}

// A transform as uniform scale, rotation and translation. False when it mirrors or
// collapses (no rotation can stand for it).
struct Similarity {
  double scale = 1;
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero();
};
bool decompose(const Mat4& m, Similarity& out) {
  const Mat3 linear = m.topLeftCorner<3, 3>();
  const double det = linear.determinant();
  if (!std::isfinite(det) || det <= 1e-300) return false;
  out.scale = std::cbrt(det);
  // The nearest rotation (polar decomposition through the SVD).
  const Eigen::JacobiSVD<Mat3> svd(linear, Eigen::ComputeFullU | Eigen::ComputeFullV);
  out.rotation = svd.matrixU() * svd.matrixV().transpose();
  out.translation = m.topRightCorner<3, 1>();
  return out.rotation.allFinite() && out.translation.allFinite();
}

struct Joint {
  const aiNode* node = nullptr;
  const aiNodeAnim* channel = nullptr;  // null: the node's static transform
  int parent = -1;                      // index into joints
  Similarity rest;                      // the node's own transform
  double scale_below = 1;               // scale its children's offsets get (metres)
  Vec3 offset_m = Vec3::Zero();
  bool end_site = false;
};

bool has_positions(const aiNodeAnim* c) { return c != nullptr && c->mNumPositionKeys > 0 && c->mPositionKeys != nullptr; }
bool has_rotations(const aiNodeAnim* c) { return c != nullptr && c->mNumRotationKeys > 0 && c->mRotationKeys != nullptr; }

}  // namespace

Mat4 to_eigen(const aiMatrix4x4& m) {
  Mat4 out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return out;
}

Expected<Clip> scene_to_clip(const aiScene& scene, unsigned animation_index, const Mat4& conversion,
                             const std::string& file, const std::string& format) {
  const aiAnimation* animation = scene.mAnimations[animation_index];
  if (animation == nullptr) return file_error(ErrorKind::bad_input, file, "animation {} is missing", animation_index);
  const std::string label = animation->mName.length > 0
                                ? fmt::format("animation {} ({})", animation_index,
                                              ps::quoted(valid_utf8(animation->mName.C_Str())))
                                : fmt::format("animation {}", animation_index);
  auto traversed = all_nodes(scene, file);
  if (!traversed) return traversed.take_error();
  const std::vector<Node>& nodes = *traversed;

  // Channels by node: the first node of each name (assimp addresses nodes by name).
  std::unordered_map<std::string, int> by_name;
  for (std::size_t i = 0; i < nodes.size(); ++i) by_name.emplace(node_name(*nodes[i].node), static_cast<int>(i));
  std::unordered_map<int, const aiNodeAnim*> channel_of;
  for (unsigned c = 0; animation->mChannels != nullptr && c < animation->mNumChannels; ++c) {
    const aiNodeAnim* channel = animation->mChannels[c];
    if (channel == nullptr || (!has_positions(channel) && !has_rotations(channel))) continue;
    const auto it = by_name.find(std::string(channel->mNodeName.C_Str(), channel->mNodeName.length));
    if (it != by_name.end()) channel_of.emplace(it->second, channel);
  }
  if (channel_of.empty()) {
    return file_error(ErrorKind::bad_input, file,
                      "{} moves no node of the scene: there is no skeleton to animate", label);
  }

  // The root: the deepest node on every animated node's path to the scene's root.
  std::vector<int> common;
  for (const auto& [index, channel] : channel_of) {
    std::vector<int> path;
    for (int i = index; i >= 0; i = nodes[static_cast<std::size_t>(i)].parent) path.push_back(i);
    std::reverse(path.begin(), path.end());
    if (common.empty()) {
      common = std::move(path);
    } else {
      std::size_t k = 0;
      while (k < common.size() && k < path.size() && common[k] == path[k]) ++k;
      common.resize(k);
    }
  }
  const int root = common.back();

  // Which nodes are animated or lead to an animated node (to keep mesh nodes out).
  std::vector<char> leads(nodes.size(), 0);
  for (std::size_t i = nodes.size(); i-- > 0;) {
    if (channel_of.count(static_cast<int>(i)) != 0) leads[i] = 1;
    if (leads[i] && nodes[i].parent >= 0) leads[static_cast<std::size_t>(nodes[i].parent)] = 1;
  }
  // The transform above the root: the file's conversion, then the root's ancestors.
  Mat4 above = conversion;
  for (std::size_t k = 0; k + 1 < common.size(); ++k) {
    above = above * to_eigen(nodes[static_cast<std::size_t>(common[k])].node->mTransformation);
  }
  Similarity base;
  if (!decompose(above, base)) {
    return file_error(ErrorKind::unsupported, file,
                      "the transform above the skeleton's root {} mirrors or collapses the scene",
                      ps::quoted(valid_utf8(node_name(*nodes[static_cast<std::size_t>(root)].node))));
  }

  // The joints, depth first from the root (nodes are in that order already).
  std::vector<Joint> joints;
  std::unordered_map<int, int> joint_of;  // node index -> joint index
  std::vector<int> child_count;
  for (std::size_t i = static_cast<std::size_t>(root); i < nodes.size(); ++i) {
    const int index = static_cast<int>(i);
    int parent = -1;
    if (index != root) {
      const auto p = joint_of.find(nodes[i].parent);
      if (p == joint_of.end()) continue;  // not below the root, or below a left-out node
      parent = p->second;
    }
    const aiNode* node = nodes[i].node;
    if (index != root && !leads[i] && node->mNumMeshes > 0) continue;  // a mesh, not a bone
    Joint joint;
    joint.node = node;
    joint.parent = parent;
    if (const auto c = channel_of.find(index); c != channel_of.end()) joint.channel = c->second;
    if (!decompose(to_eigen(node->mTransformation), joint.rest)) {
      // A zero scale (hidden bone) or a mirror: keep its rotation-free place.
      joint.rest = Similarity{};
      joint.rest.translation = to_eigen(node->mTransformation).topRightCorner<3, 1>();
      if (!joint.rest.translation.allFinite()) joint.rest.translation.setZero();
    }
    const double scale_above = parent < 0 ? base.scale : joints[static_cast<std::size_t>(parent)].scale_below;
    joint.scale_below = scale_above * joint.rest.scale;
    joint.offset_m = parent < 0 ? Vec3(base.scale * base.rotation * joint.rest.translation + base.translation)
                                : Vec3(scale_above * joint.rest.translation);
    joint_of.emplace(index, static_cast<int>(joints.size()));
    joints.push_back(joint);
    child_count.push_back(0);
    if (parent >= 0) ++child_count[static_cast<std::size_t>(parent)];
  }
  for (std::size_t j = 0; j < joints.size(); ++j) {
    joints[j].end_site = j != 0 && child_count[j] == 0 && joints[j].channel == nullptr;
  }

  RawSkeleton raw;
  raw.name = valid_utf8(std::filesystem::path(file).stem().string());
  std::unordered_set<std::string> used;
  for (const Joint& joint : joints) {
    std::string base_name = valid_utf8(node_name(*joint.node));
    if (base_name.empty()) base_name = "joint";
    std::string name = base_name;
    for (int n = 2; !used.insert(name).second; ++n) name = fmt::format("{}_{}", base_name, n);
    if (!joint.offset_m.allFinite() || joint.offset_m.cwiseAbs().maxCoeff() > kMaxLength_m) {
      return file_error(ErrorKind::bad_input, file, "node {} is placed {} m away, which is not plausible",
                        ps::quoted(name), joint.offset_m.norm());
    }
    raw.add(std::move(name), joint.parent, joint.offset_m, joint.end_site);
  }
  std::vector<int> raw_to_built;
  auto skeleton = Skeleton::build(raw, &raw_to_built);
  if (!skeleton) {
    Error error = skeleton.take_error();
    if (error.file.empty()) error.file = file;
    return error;
  }

  const double tps = ticks_per_second(*animation);
  std::vector<double> times;
  for (const Joint& joint : joints) {
    const aiNodeAnim* c = joint.channel;
    if (has_positions(c)) for (unsigned k = 0; k < c->mNumPositionKeys; ++k) times.push_back(c->mPositionKeys[k].mTime / tps);
    if (has_rotations(c)) for (unsigned k = 0; k < c->mNumRotationKeys; ++k) times.push_back(c->mRotationKeys[k].mTime / tps);
  }
  if (!std::all_of(times.begin(), times.end(), [](double t) { return std::isfinite(t); })) {
    return file_error(ErrorKind::bad_input, file, "{} has a key at a time that is not a number", label);
  }
  auto timing = sampling(times, file);
  if (!timing) return timing.take_error();
  const auto joint_count = static_cast<long long>(joints.size());
  if (timing->frames * joint_count > kMaxSamples) {
    return file_error(ErrorKind::bad_input, file, "{}: {} frames x {} joints is more than {} samples",
                      label, timing->frames, joint_count, kMaxSamples);
  }

  Clip clip;
  clip.skeleton = std::make_shared<const Skeleton>(std::move(*skeleton));
  clip.fps = timing->fps;
  clip.frames = static_cast<int>(timing->frames);
  clip.format = format;
  clip.source = file;
  clip.take_name = valid_utf8(std::string(animation->mName.C_Str(), animation->mName.length));
  const auto frames = static_cast<std::size_t>(clip.frames);
  const std::size_t count = joints.size();
  std::vector<Quat> rotations(frames * count, Quat::Identity());  // by raw joint here
  std::vector<Vec3> positions(frames * count);
  std::vector<char> moves(count, 0);
  moves[0] = 1;
  const Quat base_rotation(base.rotation);
  for (std::size_t j = 0; j < count; ++j) {
    const Joint& joint = joints[j];
    const Quat rest_rotation(joint.rest.rotation);
    const double scale_above = joint.parent < 0 ? base.scale : joints[static_cast<std::size_t>(joint.parent)].scale_below;
    for (std::size_t f = 0; f < frames; ++f) {
      const double t = timing->start_s + static_cast<double>(f) / clip.fps;
      Quat rotation = joint.end_site ? Quat::Identity()
                                     : (has_rotations(joint.channel) ? sample_rotation(*joint.channel, tps, t)
                                                                     : rest_rotation);
      Vec3 position = joint.offset_m;
      if (has_positions(joint.channel)) {
        position = sample_position(*joint.channel, tps, t);
        position = joint.parent < 0 ? Vec3(base.scale * base.rotation * position + base.translation)
                                    : Vec3(scale_above * position);
      }
      if (joint.parent < 0) rotation = base_rotation * rotation;
      if (!rotation.coeffs().allFinite() || !(rotation.norm() > 1e-12) || !position.allFinite()) {
        return file_error(ErrorKind::bad_input, file, "{}: node {} has a key that is not a finite transform",
                          label, ps::quoted(raw.joints[j].name));
      }
      if ((position - joint.offset_m).cwiseAbs().maxCoeff() > kTranslatedTolerance_m) moves[j] = 1;
      rotations[f * count + j] = rotation.normalized();
      positions[f * count + j] = position;
    }
  }
  // Into the built skeleton's order.
  std::vector<int> raw_of(count);
  for (std::size_t j = 0; j < count; ++j) raw_of[static_cast<std::size_t>(raw_to_built[j])] = static_cast<int>(j);
  for (std::size_t b = 0; b < count; ++b) {
    if (moves[static_cast<std::size_t>(raw_of[b])]) clip.translated_joints.push_back(static_cast<int>(b));
  }
  clip.rotations.resize(frames * count);
  clip.translations.resize(frames * clip.translated_joints.size());
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t b = 0; b < count; ++b) {
      clip.rotations[f * count + b] = rotations[f * count + static_cast<std::size_t>(raw_of[b])];
    }
    for (std::size_t s = 0; s < clip.translated_joints.size(); ++s) {
      const auto raw_index = static_cast<std::size_t>(raw_of[static_cast<std::size_t>(clip.translated_joints[s])]);
      clip.translations[f * clip.translated_joints.size() + s] = positions[f * count + raw_index];
    }
  }
  if (auto valid = clip.validate(); !valid) {
    Error error = valid.take_error();
    if (error.file.empty()) error.file = file;
    return error;
  }
  return clip;
}

}  // namespace ps::assimp_detail
