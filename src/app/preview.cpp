#include "app/preview.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "app/export.hpp"
#include "app/stored_skeleton.hpp"
#include "features/body_features.hpp"
#include "features/resample.hpp"

namespace ps {

Expected<Eigen::MatrixX4f> behavior_root_path(const LoadedIndex& loaded, const Index& index,
                                              std::int64_t id, int frames) {
  if (frames <= 0) return make_error(ErrorKind::usage, "behaviour {} has no frames", id);
  auto exported = export_behaviors(index, {id});
  if (!exported) return exported.take_error();
  const Clip& cut = exported->front().clip;
  const JointMapping* mapping = nullptr;
  if (const auto stored = loaded.stored_mappings.find(skeleton_json(*cut.skeleton));
      stored != loaded.stored_mappings.end()) {
    mapping = &stored->second;
  }
  auto clip = resample(cut, loaded.feature_fps);
  if (!clip) return clip.take_error();
  auto extractor = FeatureExtractor::create(clip->skeleton, mapping);
  if (!extractor) return extractor.take_error();
  FeatureMatrix joints(clip->frames, kFeatureDims);
  Eigen::MatrixX4f path(clip->frames, 4);
  extractor->run(*clip, 0, joints, path);

  // The lowest foot of the whole behaviour stands on the ground.
  float ground = std::numeric_limits<float>::infinity();
  for (Eigen::Index f = 0; f < joints.rows(); ++f) {
    for (const FeatureJoint foot : {FeatureJoint::left_foot, FeatureJoint::right_foot}) {
      ground = std::min(ground, path(f, 1) + joints(f, 3 * static_cast<int>(foot) + 1));
    }
  }
  // Relative to the first frame: start at the origin, facing +Z.
  const float x0 = path(0, 0), z0 = path(0, 2), h0 = path(0, 3);
  const float c = std::cos(-h0), s = std::sin(-h0);
  Eigen::MatrixX4f out(frames, 4);
  for (int f = 0; f < frames; ++f) {
    const Eigen::Index from = std::min<Eigen::Index>(f, path.rows() - 1);
    const float dx = path(from, 0) - x0, dz = path(from, 2) - z0;
    float heading = path(from, 3) - h0;
    heading = std::remainder(heading, 2.0f * std::numbers::pi_v<float>);
    // Ry(-h0) applied to the offset.
    out(f, 0) = c * dx + s * dz;
    out(f, 1) = path(from, 1) - ground;
    out(f, 2) = -s * dx + c * dz;
    out(f, 3) = heading;
  }
  return out;
}

}  // namespace ps
