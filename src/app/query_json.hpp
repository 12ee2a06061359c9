// The JSON of behaviours and query hits, written in one place for `behaviors --json`,
// `query --json` and the web API alike.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/query.hpp"
#include "index/index.hpp"

namespace ps {

// The source clip's file name without folder and extension ("14_06"), and its format:
// the extension in lower case without the dot ("amc", "bvh"). The same trial staged in
// two formats shares the stem.
std::string behavior_stem(const BehaviorEntry& behavior);
std::string behavior_format(const BehaviorEntry& behavior);

// {id, clip, stem, format, start_frame, end_frame (source frames, end exclusive), fps,
// duration_s, description (the behaviour's own where labels cover it, else the trial's),
// trial_description}
nlohmann::json behavior_json(const BehaviorEntry& behavior);
// behavior_json's fields and rank (1-based), score (higher is better) and distance
// (the metric's D, lower is better).
nlohmann::json hit_json(const QueryHit& hit);
nlohmann::json hits_json(const std::vector<QueryHit>& hits);

// hits_json with, for each of the first kMaxExplainedHits hits, "quality" (0..100: a
// plain match quality, match_quality of the mean joint error), "mean_error_m" and
// "limbs" ([{name, error_m, quality, moved}]), from aligning `performance` (the query's
// features: a take's on the index's query skeleton, an example's own; null: none)
// with the behaviour, the hits shared between `threads` threads.
constexpr std::size_t kMaxExplainedHits = 100;
nlohmann::json explained_hits_json(const LoadedIndex& index, const FeatureMatrix* performance,
                                   const std::vector<QueryHit>& hits, int threads = 1);

}  // namespace ps
