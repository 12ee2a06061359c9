#include "app/query_json.hpp"

#include <cctype>
#include <filesystem>

namespace ps {

std::string behavior_stem(const BehaviorEntry& b) { return std::filesystem::path(b.clip).stem().string(); }

std::string behavior_format(const BehaviorEntry& b) {
  std::string ext = std::filesystem::path(b.clip).extension().string();
  if (!ext.empty()) ext.erase(0, 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

nlohmann::json behavior_json(const BehaviorEntry& b) {
  return {{"id", b.id},
          {"clip", b.clip},
          {"stem", behavior_stem(b)},
          {"format", behavior_format(b)},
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
