// The query use case: a puppet take (or a reference clip) in, the index's behaviours
// ranked by a retrieval metric out. Wires the index (SQLite) to the in-memory
// retrieval module.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/skeleton_groups.hpp"
#include "core/error.hpp"
#include "core/worker_pool.hpp"
#include "features/feature_joints.hpp"
#include "index/index.hpp"
#include "io/read_options.hpp"
#include "puppet/take_file.hpp"
#include "retrieval/metric.hpp"
#include "retrieval/model.hpp"
#include "retrieval/rank.hpp"
#include "retrieval/settings.hpp"
#include "skeleton/skeleton.hpp"

namespace ps {

// The shortest query that is worth ranking.
constexpr double kMinQuerySeconds = 0.25;

// The defaults are the most accurate combination in `puppetsearch eval` with the
// simulated puppeteer (docs/benchmarks.md): DTW with Jvh, limbs weighted by how much
// each moved.
struct QuerySettings {
  std::string method = "dtw";
  bool jvh = true;
  int top = 10;
  // "" or "all": every limb weighs 1; "auto": by how much each moved; else a
  // comma-separated list of limbs (retrieval/weights.hpp).
  std::string limbs = "auto";
  // For retargeting onto the skeleton groups and for ranking: every core of the
  // machine by default (results do not depend on it).
  int threads = WorkerPool::default_threads();
  // Puppet takes: retarget onto the query skeleton only and rank every behaviour against
  // that (as before skeleton groups), instead of onto each skeleton group's.
  bool one_skeleton = false;
  RetrievalSettings retrieval;
};

// Everything a query needs from the index, loaded once (a session can run many
// queries against it).
struct LoadedIndex {
  // Parallel to the set's models; each skeleton group's behaviours are contiguous, in
  // the order of `groups` (one group: id order).
  std::vector<BehaviorEntry> behaviors;
  std::unique_ptr<ModelSet> set;
  std::shared_ptr<const Skeleton> query_skeleton;  // the first group's: --one-skeleton's
  std::vector<SkeletonGroup> groups;  // at least one; the query skeleton's first
  double feature_fps = 30.0;
};
Expected<LoadedIndex> load_index(const Index& index, const RetrievalSettings& settings);

// A skeleton stored as JSON in the index.
Expected<std::shared_ptr<const Skeleton>> skeleton_from_json(const std::string& json);

// Query features (frames x 42 at `fps`) from a take file retargeted onto `skeleton`,
// or from a motion clip, optionally frames [start, end) of it.
Expected<FeatureMatrix> take_features(const std::filesystem::path& take,
                                      std::shared_ptr<const Skeleton> skeleton, double fps,
                                      const JointMapping* mapping = nullptr);
// The same from a take in memory (at least kMinQuerySeconds long).
Expected<FeatureMatrix> take_features(const Take& take, std::shared_ptr<const Skeleton> skeleton,
                                      double fps, const JointMapping* mapping = nullptr);
Expected<FeatureMatrix> example_features(const std::filesystem::path& clip,
                                         std::optional<std::pair<int, int>> range, double fps,
                                         const ReadOptions& read = {},
                                         const JointMapping* mapping = nullptr);

struct QueryHit {
  int rank = 0;  // 1-based
  BehaviorEntry behavior;
  Match match;
};

Expected<std::vector<QueryHit>> run_query(const LoadedIndex& index, const FeatureMatrix& query,
                                          const QuerySettings& settings);

// A puppet take's query model retargeted onto each skeleton group's skeleton (in
// LoadedIndex::groups order), or onto the query skeleton only with `one_skeleton`;
// the groups shared between `threads` threads.
Expected<std::vector<RetrievalModel>> take_models(const LoadedIndex& index, const Take& take,
                                                  bool one_skeleton,
                                                  const JointMapping* mapping = nullptr,
                                                  int threads = 1);

// Each behaviour ranked against its own group's model (against the only model when
// there is one), merged best first; options.begin/end are ignored. `auto_limbs`: each
// model's automatic limb weights (weights.hpp) replace options.weights.
Expected<std::vector<Match>> rank_take(const LoadedIndex& index,
                                       const std::vector<RetrievalModel>& models,
                                       const Metric& metric, const RankOptions& options,
                                       bool auto_limbs);

// A puppet take against the index: take_models, then rank_take with `settings`.
Expected<std::vector<QueryHit>> run_take_query(const LoadedIndex& index, const Take& take,
                                               const QuerySettings& settings,
                                               const JointMapping* mapping = nullptr);
Expected<std::vector<QueryHit>> run_take_query(const LoadedIndex& index,
                                               const std::filesystem::path& take,
                                               const QuerySettings& settings,
                                               const JointMapping* mapping = nullptr);

}  // namespace ps
