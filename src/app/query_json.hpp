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
// duration_s, description}
nlohmann::json behavior_json(const BehaviorEntry& behavior);
// behavior_json's fields and rank (1-based), score (higher is better) and distance
// (the metric's D, lower is better).
nlohmann::json hit_json(const QueryHit& hit);
nlohmann::json hits_json(const std::vector<QueryHit>& hits);

}  // namespace ps
