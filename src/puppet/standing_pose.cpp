#include "puppet/standing_pose.hpp"

#include <algorithm>

#include "features/body_features.hpp"

namespace ps {

namespace {

constexpr int kMaxSampledFrames = 256;

// The torso joints whose body-centred positions make the torso's shape.
constexpr FeatureJoint kTorso[] = {FeatureJoint::left_hip,       FeatureJoint::right_hip,
                                   FeatureJoint::left_shoulder,  FeatureJoint::right_shoulder,
                                   FeatureJoint::neck,           FeatureJoint::head};

}  // namespace

Expected<std::vector<Quat>> standing_pose(const Clip& clip, const JointMapping* mapping) {
  if (!clip.skeleton || clip.frames <= 0) return std::vector<Quat>{};
  auto extractor = FeatureExtractor::create(clip.skeleton, mapping);
  if (!extractor) return extractor.take_error();
  const int samples = std::min(clip.frames, kMaxSampledFrames);
  constexpr int kDims = 3 * static_cast<int>(std::size(kTorso));
  Eigen::MatrixXd torso(samples, kDims);
  std::vector<int> frames(samples);
  FeatureMatrix row(1, kFeatureDims);
  for (int i = 0; i < samples; ++i) {
    frames[i] = static_cast<int>(static_cast<long long>(i) * clip.frames / samples);
    extractor->run(clip, frames[i], row);
    for (std::size_t k = 0; k < std::size(kTorso); ++k) {
      const int column = 3 * static_cast<int>(kTorso[k]);
      for (int d = 0; d < 3; ++d) torso(i, 3 * static_cast<int>(k) + d) = row(0, column + d);
    }
  }
  // The median of each coordinate: a typical torso that brief bends do not move.
  Eigen::RowVectorXd median(kDims);
  std::vector<double> column(samples);
  for (int d = 0; d < kDims; ++d) {
    for (int i = 0; i < samples; ++i) column[i] = torso(i, d);
    std::nth_element(column.begin(), column.begin() + samples / 2, column.end());
    median[d] = column[samples / 2];
  }
  int best = 0;
  (torso.rowwise() - median).rowwise().squaredNorm().minCoeff(&best);
  const auto local = clip.frame_rotations(frames[best]);
  return std::vector<Quat>(local.begin(), local.end());
}

Expected<std::vector<Quat>> torso_pose_for(const Clip& clip, const JointMapping* mapping) {
  if (!clip.skeleton) return std::vector<Quat>{};
  auto extractor = FeatureExtractor::create(clip.skeleton, mapping);
  if (!extractor) return extractor.take_error();
  if (extractor->rest_stands()) return std::vector<Quat>{};
  return standing_pose(clip, mapping);
}

}  // namespace ps
