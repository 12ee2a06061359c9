#include "retrieval/group_rank.hpp"

#include <algorithm>

#include "core/worker_pool.hpp"

namespace ps {

Expected<std::vector<Match>> rank_groups(const ModelSet& set, std::span<const GroupRange> groups,
                                         std::span<const RetrievalModel> models,
                                         const Metric& metric, const RankOptions& options,
                                         const LimbChoice& limbs) {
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

Expected<std::vector<Match>> rank_groups(const ModelSet& set, std::span<const GroupRange> groups,
                                         const QueryModelMaker& make_models, const Metric& metric,
                                         const RankOptions& options, const LimbChoice& limbs) {
  WorkerPool::shared().expect(options.threads);
  auto models = make_models();
  if (!models) return models.take_error();
  return rank_groups(set, groups, *models, metric, options, limbs);
}

}  // namespace ps
