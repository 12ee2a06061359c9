// Skeletons as the index stores them, and what a puppet take needs to become features
// on one of them, built once when the index is loaded.
//
// A skeleton's joint mapping (`import --map`) is stored with it, so every later path
// (segmentation, skeleton groups, take and example queries, the web page) finds its
// feature joints the same way the import did, without being given the map again.
#pragma once

#include <memory>
#include <span>
#include <string>

#include "core/error.hpp"
#include "features/body_features.hpp"
#include "features/feature_joints.hpp"
#include "puppet/retarget.hpp"
#include "puppet/take_file.hpp"
#include "skeleton/skeleton.hpp"

namespace ps {

struct StoredSkeleton {
  std::shared_ptr<const Skeleton> skeleton;
  JointMapping mapping;  // empty: the feature joints are found by name
  // A rig whose rest pose does not stand: the standing pose measured from its first
  // imported clip (puppet/standing_pose.hpp), whose torso retargeting keeps. Empty
  // for every rig that stands at rest.
  std::vector<Quat> torso_pose;

  const JointMapping* mapping_or_null() const { return mapping.empty() ? nullptr : &mapping; }
};

// The index's JSON for a skeleton: {"joints": [{name, parent, offset_m, end_site}...]}
// and, when a mapping is given and not empty, "mapping": {feature joint: joint name},
// and when a torso pose is given, "torso_pose": [[w, x, y, z] per joint].
// No name: identical skeletons of different files share one row of the index.
std::string skeleton_json(const Skeleton& skeleton, const JointMapping* mapping = nullptr,
                          std::span<const Quat> torso_pose = {});
Expected<StoredSkeleton> skeleton_from_json(const std::string& json);

// A skeleton ready for queries: its retargeter and feature extractor, built once.
// Immutable and shared by every query and thread.
class QuerySkeleton {
 public:
  // An error when the skeleton's feature joints cannot be found or driven.
  static Expected<std::shared_ptr<const QuerySkeleton>> create(StoredSkeleton stored);

  const std::shared_ptr<const Skeleton>& skeleton() const { return stored_.skeleton; }

  // frames x 42 features at `fps` of the take retargeted onto this skeleton; a take
  // shorter than `min_seconds` is a usage error naming it.
  Expected<FeatureMatrix> take_features(const Take& take, double fps, double min_seconds) const;
  // Features of poses already at `fps` (one row per pose).
  Expected<FeatureMatrix> pose_features(std::span<const PuppetPose> poses, double fps) const;

 private:
  QuerySkeleton(StoredSkeleton stored, Retargeter retargeter, FeatureExtractor extractor)
      : stored_(std::move(stored)), retargeter_(std::move(retargeter)), extractor_(std::move(extractor)) {}
  StoredSkeleton stored_;
  Retargeter retargeter_;
  FeatureExtractor extractor_;
};

}  // namespace ps
