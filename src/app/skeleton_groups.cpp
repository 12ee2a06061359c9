// Gathering the index's skeletons into groups of like proportions (skeleton_groups.hpp).
#include "app/skeleton_groups.hpp"

#include <algorithm>

#include "app/query.hpp"
#include "features/body_features.hpp"
#include "puppet/retarget.hpp"

namespace ps {

Expected<Eigen::VectorXf> tpose_features(std::shared_ptr<const Skeleton> skeleton) {
  auto retargeter = Retargeter::create(skeleton);
  if (!retargeter) return retargeter.take_error();
  const PuppetPose tpose;  // every angle 0, torso upright
  auto clip = retargeter->clip(std::span<const PuppetPose>(&tpose, 1), 30.0);
  if (!clip) return clip.take_error();
  auto extractor = FeatureExtractor::create(std::move(skeleton));
  if (!extractor) return extractor.take_error();
  const FeatureMatrix features = extractor->run(*clip);
  return Eigen::VectorXf(features.row(0).transpose());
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
    auto skeleton = skeleton_from_json(entry->definition);
    if (!skeleton) return skeleton.take_error();
    auto features = tpose_features(*skeleton);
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
      out.groups.push_back(SkeletonGroup{*skeleton, entry->name, {}, 0, 0});
      leaders.push_back(features ? std::optional<Eigen::VectorXf>(std::move(*features)) : std::nullopt);
    }
    out.groups[static_cast<std::size_t>(group)].members.push_back(entry->id);
    out.group_of[entry->id] = group;
  }
  return out;
}

}  // namespace ps
