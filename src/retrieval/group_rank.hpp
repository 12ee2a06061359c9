// The one entry point for ranking a query against a ModelSet whose behaviours fall
// into contiguous groups, each compared with its own query model (the skeleton groups
// of app/skeleton_groups.hpp: a puppet take retargeted onto each group's skeleton).
//
// Scores are per behaviour (rank.hpp), so the groups' rankings merge by score: each
// group's top N holds every member of the merged top N, and once N are merged a later
// group need not return what scores below the N-th (RankOptions::min_score).
#pragma once

#include <functional>
#include <span>
#include <vector>

#include "core/error.hpp"
#include "retrieval/candidates.hpp"
#include "retrieval/metric.hpp"
#include "retrieval/model.hpp"
#include "retrieval/rank.hpp"
#include "retrieval/weights.hpp"

namespace ps {

// Behaviours [begin, end) of the set.
struct GroupRange {
  int begin = 0, end = 0;
};

// A candidate stage for a ranking (candidates.hpp): the `count` behaviours nearest
// each query model, their union ranked (RankOptions::candidates). None without an index
// or with a count of 0.
struct CandidateStage {
  const CandidateIndex* index = nullptr;
  int count = 0;
  bool on() const { return index != nullptr && count > 0; }
};

// One query model per group (in `groups` order), or a single model for the whole set
// (then `groups` is ignored). `limbs` sets each model's weights (options.weights and
// options.begin/end are ignored). Best first, at most options.top_n.
Expected<std::vector<Match>> rank_groups(const ModelSet& set, std::span<const GroupRange> groups,
                                         std::span<const RetrievalModel> models,
                                         const Metric& metric, const RankOptions& options,
                                         const LimbChoice& limbs, const CandidateStage& stage = {});

// The same, the models made by `make_models` (retargeting a take, say) while the
// ranking's threads (options.threads) get ready, so that they spin rather than sleep
// through the query's serial steps.
using QueryModelMaker = std::function<Expected<std::vector<RetrievalModel>>()>;
Expected<std::vector<Match>> rank_groups(const ModelSet& set, std::span<const GroupRange> groups,
                                         const QueryModelMaker& make_models, const Metric& metric,
                                         const RankOptions& options, const LimbChoice& limbs,
                                         const CandidateStage& stage = {});

}  // namespace ps
