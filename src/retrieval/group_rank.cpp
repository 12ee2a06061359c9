#include "retrieval/group_rank.hpp"

#include <algorithm>

#include "core/worker_pool.hpp"

namespace ps {
namespace {

Expected<std::vector<Match>> rank_each_group(const ModelSet& set, std::span<const GroupRange> groups,
                                             std::span<const RetrievalModel> models, const Metric& metric,
                                             const RankOptions& options, const LimbChoice& limbs) {
  if (models.empty() || (models.size() > 1 && models.size() != groups.size())) {
    return make_error(ErrorKind::internal, "{} query models for {} behaviour groups", models.size(),
                      groups.size());
  }
  RankOptions part = options;
  part.begin = 0;
  part.end = -1;
  if (models.size() == 1) {
    part.weights = limbs.weights(models.front().velocity_histogram);
    return rank(models.front(), set, metric, part);
  }
  std::vector<Match> merged;
  for (std::size_t g = 0; g < models.size(); ++g) {
    if (groups[g].begin == groups[g].end) continue;
    part.begin = groups[g].begin;
    part.end = groups[g].end;
    part.weights = limbs.weights(models[g].velocity_histogram);
    auto matches = rank(models[g], set, metric, part);
    if (!matches) return matches.take_error();
    merged.insert(merged.end(), matches->begin(), matches->end());
    std::sort(merged.begin(), merged.end(), ranks_before);
    if (options.top_n > 0 && merged.size() >= static_cast<std::size_t>(options.top_n)) {
      merged.resize(static_cast<std::size_t>(options.top_n));
      part.min_score = merged.back().score;
    }
  }
  return merged;
}

// Rank fusion (rank_fusion.cpp): each part ranks over every group, the ranks are
// fused. The best 3k of each part count (every behaviour for a full ranking).
Expected<std::vector<Match>> rank_fused(const ModelSet& set, std::span<const GroupRange> groups,
                                        std::span<const RetrievalModel> models, const FusedParts& parts,
                                        const RankOptions& options, const LimbChoice& limbs) {
  const int depth = options.top_n > 0 ? std::max(3 * parts.k, options.top_n) : set.size();
  RankOptions part = options;
  part.top_n = depth;
  std::vector<int> pose_rank(static_cast<std::size_t>(set.size()), depth + 1), move_rank = pose_rank;
  for (auto [metric, ranks] : {std::pair{parts.pose, &pose_rank}, std::pair{parts.move, &move_rank}}) {
    part.candidates = metric == parts.pose ? options.candidates : std::span<const int>{};  // see rank_fusion.cpp
    auto top = rank_each_group(set, groups, models, *metric, part, limbs);
    if (!top) return top.take_error();
    for (std::size_t r = 0; r < top->size(); ++r) (*ranks)[static_cast<std::size_t>((*top)[r].index)] = static_cast<int>(r) + 1;
  }
  std::vector<Match> fused;
  for (int b = 0; b < set.size(); ++b) {
    const auto i = static_cast<std::size_t>(b);
    if (pose_rank[i] > depth && move_rank[i] > depth && options.top_n > 0) continue;  // below every listed one
    Match m;
    m.index = b;
    m.distance = parts.distance(pose_rank[i], move_rank[i]);
    m.score = -m.distance;
    fused.push_back(m);
  }
  std::sort(fused.begin(), fused.end(), ranks_before);
  if (options.top_n > 0 && fused.size() > static_cast<std::size_t>(options.top_n)) {
    fused.resize(static_cast<std::size_t>(options.top_n));
  }
  return fused;
}

}  // namespace

Expected<std::vector<Match>> rank_groups(const ModelSet& set, std::span<const GroupRange> groups,
                                         std::span<const RetrievalModel> models,
                                         const Metric& metric, const RankOptions& options,
                                         const LimbChoice& limbs, const CandidateStage& stage) {
  std::vector<int> candidates;
  RankOptions staged = options;
  if (stage.on()) {
    if (stage.index->size() != set.size()) {
      return make_error(ErrorKind::internal, "a candidate index of {} behaviours for a set of {}", stage.index->size(),
                        set.size());
    }
    candidates = stage.index->nearest(models, stage.count);
    staged.candidates = candidates;
  }
  if (const FusedParts* parts = metric.fused()) return rank_fused(set, groups, models, *parts, staged, limbs);
  return rank_each_group(set, groups, models, metric, staged, limbs);
}

Expected<std::vector<Match>> rank_groups(const ModelSet& set, std::span<const GroupRange> groups,
                                         const QueryModelMaker& make_models, const Metric& metric,
                                         const RankOptions& options, const LimbChoice& limbs,
                                         const CandidateStage& stage) {
  WorkerPool::shared().expect(options.threads);
  auto models = make_models();
  if (!models) return models.take_error();
  return rank_groups(set, groups, *models, metric, options, limbs, stage);
}

}  // namespace ps
