#include "app/query_json.hpp"

namespace ps {

nlohmann::json behavior_json(const BehaviorEntry& b) {
  return {{"id", b.id},
          {"clip", b.clip},
          {"start_frame", b.start_frame},
          {"end_frame", b.end_frame},
          {"fps", b.fps},
          {"duration_s", b.duration_s()},
          {"description", b.description}};
}

nlohmann::json hit_json(const QueryHit& hit) {
  nlohmann::json out = behavior_json(hit.behavior);
  out["rank"] = hit.rank;
  out["score"] = hit.match.score;
  out["distance"] = hit.match.distance;
  return out;
}

nlohmann::json hits_json(const std::vector<QueryHit>& hits) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& hit : hits) out.push_back(hit_json(hit));
  return out;
}

}  // namespace ps
