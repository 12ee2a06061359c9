#include "features/positions_features.hpp"

#include <cmath>

#include "features/resample.hpp"

namespace ps {

Status validate_positions(const JointPositions& rig) {
  const int joints = rig.joints();
  if (joints == 0) return file_error(ErrorKind::usage, rig.source, "the rig has no joints");
  if (static_cast<int>(rig.parents.size()) != joints) {
    return file_error(ErrorKind::usage, rig.source, "{} joint names but {} parents", joints, rig.parents.size());
  }
  if (!rig.end_sites.empty() && static_cast<int>(rig.end_sites.size()) != joints) {
    return file_error(ErrorKind::usage, rig.source, "{} joint names but {} end-site flags", joints,
                      rig.end_sites.size());
  }
  for (int j = 0; j < joints; ++j) {
    const int p = rig.parents[static_cast<std::size_t>(j)];
    if (p < -1 || p >= joints || p == j) {
      return file_error(ErrorKind::usage, rig.source, "joint {} ('{}') has parent {}, not -1 or another joint's index",
                        j, rig.names[static_cast<std::size_t>(j)], p);
    }
  }
  if (rig.frames < 1) return file_error(ErrorKind::usage, rig.source, "the positions have no frame");
  if (rig.positions_m.size() != static_cast<std::size_t>(rig.frames) * static_cast<std::size_t>(joints)) {
    return file_error(ErrorKind::usage, rig.source, "{} positions for {} frames of {} joints", rig.positions_m.size(),
                      rig.frames, joints);
  }
  if (!(rig.fps > 0) || !std::isfinite(rig.fps)) {
    return file_error(ErrorKind::usage, rig.source, "the frame rate must be a positive number, got {}", rig.fps);
  }
  for (std::size_t i = 0; i < rig.positions_m.size(); ++i) {
    if (!rig.positions_m[i].allFinite()) {
      return file_error(ErrorKind::usage, rig.source, "joint '{}' of frame {} is not a finite position",
                        rig.names[i % rig.names.size()], i / rig.names.size());
    }
  }
  return ok();
}

Expected<Skeleton> skeleton_from_positions(const JointPositions& rig, std::vector<int>& built_of_input) {
  if (auto valid = validate_positions(rig); !valid) return valid.take_error();
  RawSkeleton raw;
  raw.name = rig.source;
  int roots = 0;
  for (const int p : rig.parents) roots += p < 0 ? 1 : 0;
  // Raw joint j + shift is input joint j; joint 0 is the common root when there is one.
  const int shift = roots > 1 ? 1 : 0;
  if (shift != 0) raw.add("<origin>", -1, Vec3::Zero());
  for (int j = 0; j < rig.joints(); ++j) {
    const int p = rig.parents[static_cast<std::size_t>(j)];
    const Vec3 offset = p < 0 ? rig.at(0, j) : Vec3(rig.at(0, j) - rig.at(0, p));
    const bool end_site = !rig.end_sites.empty() && rig.end_sites[static_cast<std::size_t>(j)] != 0;
    raw.add(rig.names[static_cast<std::size_t>(j)], p < 0 ? (shift != 0 ? 0 : -1) : p + shift, offset, end_site);
  }
  std::vector<int> raw_to_built;
  auto built = Skeleton::build(raw, &raw_to_built);
  if (!built) return with_context(built.take_error(), "", rig.source);
  built_of_input.assign(raw_to_built.begin() + shift, raw_to_built.end());
  return built;
}

Expected<JointPositions> resample_positions(const JointPositions& rig, double fps) {
  if (auto valid = validate_positions(rig); !valid) return valid.take_error();
  if (!(fps > 0.0) || !std::isfinite(fps) || fps > 10000.0) {
    return make_error(ErrorKind::usage, "frame rate must be between 0 and 10000, got {}", fps);
  }
  const std::int64_t count = resampled_frame_count(rig.frames, rig.fps, fps);
  const auto joints = static_cast<std::size_t>(rig.joints());
  if (count > kMaxResampledFrames || count * static_cast<std::int64_t>(joints) > kMaxResampledSamples) {
    return file_error(ErrorKind::bad_input, rig.source,
                      "{} frames at {:g} fps resampled to {:g} fps would be more than {} frames or {} joint samples",
                      rig.frames, rig.fps, fps, kMaxResampledFrames, kMaxResampledSamples);
  }
  JointPositions out = rig;
  out.fps = fps;
  out.frames = static_cast<int>(count);
  out.positions_m.resize(static_cast<std::size_t>(count) * joints);
  for (int k = 0; k < out.frames; ++k) {
    // The same source times as resample(), so a clip's frames land where its
    // resampled rotations put them.
    const double source = k * rig.fps / fps;
    int i = static_cast<int>(std::floor(source));
    double t = source - i;
    if (i >= rig.frames - 1) i = rig.frames - 1, t = 0.0;
    const int i1 = std::min(i + 1, rig.frames - 1);
    for (std::size_t j = 0; j < joints; ++j) {
      const Vec3& a = rig.at(i, static_cast<int>(j));
      const Vec3& b = rig.at(i1, static_cast<int>(j));
      out.positions_m[static_cast<std::size_t>(k) * joints + j] = t == 0.0 ? a : Vec3((1.0 - t) * a + t * b);
    }
  }
  return out;
}

Expected<FeatureMatrix> positions_features(const JointPositions& rig, const Vec3& up,
                                           const JointMapping* mapping) {
  std::vector<int> built_of_input;
  auto skeleton = skeleton_from_positions(rig, built_of_input);
  if (!skeleton) return skeleton.take_error();
  auto map = map_feature_joints(*skeleton, mapping);
  if (!map) return with_context(map.take_error(), "", rig.source);
  // Input joint of each skeleton joint (the common root, if any, is no input joint).
  std::vector<int> input_of_built(static_cast<std::size_t>(skeleton->size()), -1);
  for (int j = 0; j < rig.joints(); ++j) input_of_built[static_cast<std::size_t>(built_of_input[static_cast<std::size_t>(j)])] = j;
  auto position = [&](int frame, int built) -> Vec3 {
    const int j = input_of_built[static_cast<std::size_t>(built)];
    return j < 0 ? Vec3::Zero() : rig.at(frame, j);
  };
  auto joint = [&](FeatureJoint k) { return map->joints[static_cast<int>(k)]; };
  Vec3 previous_left =
      along_ground(position(0, joint(FeatureJoint::left_hip)) - position(0, joint(FeatureJoint::right_hip)), up);
  PelvisFacing pelvis;
  if (rig.rest_m.size() == static_cast<std::size_t>(rig.joints())) {
    auto rest = [&](int built) -> Vec3 {
      const int j = input_of_built[static_cast<std::size_t>(built)];
      return j < 0 ? Vec3::Zero() : rig.rest_m[static_cast<std::size_t>(j)];
    };
    pelvis = pelvis_facing_at_rest(rest(map->root), rest(joint(FeatureJoint::left_hip)),
                                   rest(joint(FeatureJoint::right_hip)), up);
  }
  FeatureMatrix features(rig.frames, kFeatureDims);
  for (int f = 0; f < rig.frames; ++f) {
    const BodyPoints points{position(f, map->root), position(f, joint(FeatureJoint::left_hip)),
                            position(f, joint(FeatureJoint::right_hip)),
                            position(f, joint(FeatureJoint::left_shoulder)),
                            position(f, joint(FeatureJoint::right_shoulder))};
    const Mat3 body_R_world = body_frame_from_positions(points, pelvis, up, previous_left);
    previous_left = body_R_world.row(0).transpose();
    const Vec3 origin = position(f, map->root);
    for (int k = 0; k < kFeatureJointCount; ++k) {
      const Vec3 p = body_R_world * (position(f, map->joints[static_cast<std::size_t>(k)]) - origin);
      features(f, 3 * k + 0) = static_cast<float>(p.x());
      features(f, 3 * k + 1) = static_cast<float>(p.y());
      features(f, 3 * k + 2) = static_cast<float>(p.z());
    }
  }
  return features;
}

}  // namespace ps
