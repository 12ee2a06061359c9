// Skeleton groups: the index's skeletons gathered by proportions, so that a puppet
// take is retargeted once per group and each behaviour is compared with the take on
// (nearly) its own skeleton rather than on one skeleton for the whole index.
//
// Proportions are compared where the features see them: the 14 feature joints'
// body-centred positions with the skeleton in the puppet's T-pose (a neutral take
// retargeted onto it), so two skeletons that would give the same take the same
// features to within the tolerance share a group.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "app/stored_skeleton.hpp"
#include "core/error.hpp"
#include "index/index.hpp"
#include "skeleton/skeleton.hpp"

namespace ps {

// Skeletons whose T-pose feature joints all lie within this of the group's first
// skeleton's share its group. CMU's per-subject ASF skeletons differ by up to 6 cm
// from subject 14's (docs/benchmarks.md); the cgspeed BVH conversions by 13 cm.
constexpr double kSkeletonGroupTolerance_m = 0.04;

struct SkeletonGroup {
  std::shared_ptr<const Skeleton> skeleton;  // takes are retargeted onto it
  // Its retargeter and feature extractor with its stored joint mapping, built once;
  // null when its feature joints cannot be found (then `unmapped` says why).
  std::shared_ptr<const QuerySkeleton> query;
  std::optional<Error> unmapped;
  std::string name;                          // its name
  std::vector<std::int64_t> members;         // skeleton ids (SkeletonEntry::id), it first
};

// The 42 T-pose features (frames x 42 row of body_features.hpp) of a skeleton.
Eigen::VectorXf tpose_features(const QuerySkeleton& skeleton);

// The largest distance between corresponding joints of two T-pose feature vectors, m.
double proportion_difference_m(const Eigen::VectorXf& a, const Eigen::VectorXf& b);

struct SkeletonGrouping {
  std::vector<SkeletonGroup> groups;
  // Every skeleton's stored joint mapping (when it has one) by its joints-only JSON
  // (skeleton_json without a mapping), read while grouping.
  std::map<std::string, JointMapping> stored_mappings;
  std::map<std::int64_t, int> group_of;  // skeleton id -> position in groups
};

// Groups `skeletons`: `first` (when given and present) leads the first group, then the
// others by descending behaviour count each join the first group whose leader is within
// `tolerance_m`, or lead a new one. A skeleton whose joints cannot be found joins the
// first group (it is queried as it was before groups existed).
Expected<SkeletonGrouping> group_skeletons(const std::vector<SkeletonEntry>& skeletons,
                                           std::optional<std::int64_t> first, double tolerance_m);

}  // namespace ps
