// Gathering the index's skeletons into groups of like proportions (skeleton_groups.hpp).
#include "app/skeleton_groups.hpp"

#include <algorithm>

#include "features/body_features.hpp"
#include "puppet/retarget.hpp"

namespace ps {

Eigen::VectorXf tpose_features(const QuerySkeleton& skeleton) {
  const PuppetPose tpose;  // every angle 0, torso upright
  auto features = skeleton.pose_features(std::span<const PuppetPose>(&tpose, 1), 30.0);
  // One pose of a skeleton whose retargeter was built cannot fail.
  if (!features) return Eigen::VectorXf::Zero(kFeatureDims);
  return Eigen::VectorXf(features->row(0).transpose());
}

double proportion_difference_m(const Eigen::VectorXf& a, const Eigen::VectorXf& b) {
  double largest = 0;
  for (int j = 0; j < kFeatureJointCount; ++j) {
    largest = std::max(largest, static_cast<double>((a.segment<3>(3 * j) - b.segment<3>(3 * j)).norm()));
  }
  return largest;
}

Expected<SkeletonGrouping> group_skeletons(const std::vector<SkeletonEntry>& skeletons,
                                           std::optional<std::int64_t> first, double tolerance_m) {
  std::vector<const SkeletonEntry*> order;
  for (const auto& s : skeletons) order.push_back(&s);
  // The first skeleton, then the most used, so each group is led by its most common.
  std::stable_sort(order.begin(), order.end(), [&](const SkeletonEntry* a, const SkeletonEntry* b) {
    const bool a_first = first && a->id == *first, b_first = first && b->id == *first;
    if (a_first != b_first) return a_first;
    return a->behaviors > b->behaviors;
  });
  SkeletonGrouping out;
  std::vector<std::optional<Eigen::VectorXf>> leaders;  // T-pose features of each group's first
  for (const SkeletonEntry* entry : order) {
    auto stored = skeleton_from_json(entry->definition);
    if (!stored) return stored.take_error();
    const auto skeleton = stored->skeleton;
    if (!stored->mapping.empty()) out.stored_mappings[skeleton_json(*skeleton)] = stored->mapping;
    auto query = QuerySkeleton::create(std::move(*stored));
    std::optional<Eigen::VectorXf> features;
    if (query) features = tpose_features(**query);
    int group = -1;
    if (out.groups.empty()) {
      group = -1;
    } else if (!features) {
      group = 0;
    } else {
      for (std::size_t g = 0; g < leaders.size() && group < 0; ++g) {
        if (leaders[g] && proportion_difference_m(*leaders[g], *features) <= tolerance_m) {
          group = static_cast<int>(g);
        }
      }
    }
    if (group < 0) {
      group = static_cast<int>(out.groups.size());
      SkeletonGroup led;
      led.skeleton = skeleton;
      led.name = entry->name;
      if (query) {
        led.query = std::move(*query);
      } else {
        led.unmapped = query.take_error();
      }
      out.groups.push_back(std::move(led));
      leaders.push_back(std::move(features));
    }
    out.groups[static_cast<std::size_t>(group)].members.push_back(entry->id);
    out.group_of[entry->id] = group;
  }
  return out;
}

}  // namespace ps
