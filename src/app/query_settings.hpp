// A query's settings, their defaults and their one validation, shared by the command
// line, the web API and eval: what a user may ask for and what the index can answer.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/worker_pool.hpp"
#include "retrieval/settings.hpp"
#include "retrieval/weights.hpp"

namespace ps {

struct LoadedIndex;

// The shortest query that is worth ranking.
constexpr double kMinQuerySeconds = 0.25;
// The longest query (a take or an example clip): far above any performance, and it
// bounds a query's time and memory (a take of two samples 17,000 s apart would
// otherwise be resampled into half a million frames).
constexpr double kMaxQuerySeconds = 120.0;
// The most matches one query returns.
constexpr int kMaxTop = 100000;
// The most candidates a query may ask the candidate stage for.
constexpr int kMaxCandidates = 100000000;

// The defaults are the protocol's choice (docs/benchmarks.md: chosen on some seeds of
// one simulated puppeteer, held out on other seeds of the other, both ways): DTW fused
// by ranks with MSM at a quarter of DTW's weight (RetrievalSettings::
// fusion_move_weight), each with Jvh, limbs weighted by how much each moved.
struct QuerySettings {
  std::string method = "fuse-dtw-msm";  // a metric_names() name
  bool jvh = true;             // combine with the joint velocity histogram (eq. 9-11)
  int top = 10;                // matches returned, 1..kMaxTop
  LimbChoice limbs = LimbChoice::automatic();
  // For retargeting onto the skeleton groups and for ranking: every core of the
  // machine by default (results do not depend on it).
  int threads = WorkerPool::default_threads();
  // Puppet takes: retarget onto the query skeleton only and rank every behaviour against
  // that (as before skeleton groups), instead of onto each skeleton group's.
  bool one_skeleton = false;
  // The candidate stage (retrieval/candidates.hpp), where the index has one (indexes
  // of kCandidateStageFrom behaviours or more): -1 (auto) keeps
  // default_candidate_count behaviours for DTW and fuse-dtw-msm and none for the
  // other methods, whose bounds are cheap; 0 ranks every behaviour; N > 0 keeps N
  // for any method.
  int candidates = -1;
  RetrievalSettings retrieval;

  // Usage error naming the first bad field: an unknown method, top or threads out of
  // range, more subspace dimensions than the index stores, bad retrieval settings.
  // Whether the index can answer the method (GP-LVM needs models) is the metric's
  // own check, made by every ranking (rank.hpp).
  Status validate() const;
};

// The methods `index` can answer (each metric's check), in metric_names() order.
std::vector<std::string> answerable_methods(const LoadedIndex& index);

// Settings from a JSON object's "method", "jvh", "limbs", "top", "one_skeleton" and
// "candidates" (each optional, defaults as above), validated. Usage error naming a field of the
// wrong type.
Expected<QuerySettings> query_settings_from_json(const nlohmann::json& body);
// Those five fields of `settings`: what the web page starts with.
nlohmann::json query_settings_json(const QuerySettings& settings);

}  // namespace ps
