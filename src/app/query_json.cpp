#include "app/query_json.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <optional>

#include "core/worker_pool.hpp"
#include "features/velocity_histogram.hpp"
#include "retrieval/explain.hpp"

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
          {"description", b.description},
          {"trial_description", b.trial_description}};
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

nlohmann::json explained_hits_json(const LoadedIndex& index, const FeatureMatrix* performance,
                         const std::vector<QueryHit>& hits, int threads) {
  using nlohmann::json;
  json out = hits_json(hits);
  const std::size_t explained = std::min(hits.size(), kMaxExplainedHits);
  if (performance == nullptr || performance->rows() == 0 || !index.set) return out;
  const Eigen::VectorXf histogram = joint_velocity_histogram(*performance);
  // Each hit's alignment is independent: the threads take hits in turn.
  std::vector<std::optional<MatchExplanation>> why(explained);
  std::atomic<std::size_t> next{0};
  WorkerPool::shared().run(std::max(1, std::min<int>(threads, static_cast<int>(explained))), [&] {
    for (std::size_t h = next++; h < explained; h = next++) {
      const int b = hits[h].match.index;
      if (b < 0 || b >= index.set->size()) continue;
      why[h] = explain_match(*performance, index.set->model(b).features, histogram);
    }
  });
  for (std::size_t h = 0; h < explained; ++h) {
    if (!why[h]) continue;
    json& hit = out[h];
    hit["quality"] = match_quality(why[h]->mean_error_m);
    hit["mean_error_m"] = std::round(why[h]->mean_error_m * 1e4) / 1e4;
    json limbs = json::array();
    for (int l = 0; l < kLimbCount; ++l) {
      const LimbMatch& limb = why[h]->limbs[static_cast<std::size_t>(l)];
      limbs.push_back({{"name", std::string(limb_name(static_cast<Limb>(l)))},
                       {"error_m", std::round(limb.error_m * 1e4) / 1e4},
                       {"quality", match_quality(limb.error_m)},
                       {"moved", std::round(limb.moved * 1e3) / 1e3}});
    }
    hit["limbs"] = std::move(limbs);
  }
  return out;
}

}  // namespace ps
