// The query use case: a puppet take (or a reference clip) in, the index's behaviours
// ranked by a retrieval metric out. Wires the index (SQLite) to the in-memory
// retrieval module; every caller (command line, web API, eval, bench) goes through
// load_index once and then run_query / run_take_query.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "app/query_settings.hpp"
#include "app/skeleton_groups.hpp"
#include "app/stored_skeleton.hpp"
#include "core/error.hpp"
#include "features/feature_joints.hpp"
#include "index/index.hpp"
#include "io/read_options.hpp"
#include "puppet/take_file.hpp"
#include "retrieval/candidates.hpp"
#include "retrieval/group_rank.hpp"
#include "retrieval/metric.hpp"
#include "retrieval/model.hpp"
#include "retrieval/rank.hpp"
#include "retrieval/settings.hpp"
#include "skeleton/skeleton.hpp"

namespace ps {

// Everything a query needs from the index, loaded and built once (a session runs many
// queries against it); immutable afterwards, so queries may share it.
struct LoadedIndex {
  // Parallel to the set's models; each skeleton group's behaviours are contiguous, in
  // the order of `groups` (one group: id order).
  std::vector<BehaviorEntry> behaviors;
  std::unique_ptr<ModelSet> set;
  std::vector<SkeletonGroup> groups;  // at least one; the query skeleton's first
  std::vector<GroupRange> ranges;     // each group's behaviours, parallel to `groups`
  // The first group's skeleton ready for takes: `--one-skeleton`'s and the web page's
  // live view. Null when its joints cannot be mapped (`query_skeleton_error` says why).
  std::shared_ptr<const QuerySkeleton> query_skeleton;
  std::optional<Error> query_skeleton_error;
  // Every stored skeleton's joint mapping by its joints-only JSON (skeleton_json
  // without a mapping), so an example clip of an imported rig maps as it did.
  std::map<std::string, JointMapping> stored_mappings;
  double feature_fps = 30.0;
  // Whether the set views the precomputed query file (app/query_file.hpp) rather than
  // being built from the index's rows.
  bool from_query_file = false;
  // The candidate stage's index (retrieval/candidates.hpp) for sets of at least
  // LoadOptions::candidates_from behaviours; null below.
  std::shared_ptr<const CandidateIndex> candidates;

  // The query skeleton, or the error that explains why there is none.
  Expected<std::shared_ptr<const QuerySkeleton>> take_skeleton() const;
};
// use_query_file false: from the index's rows, neither reading nor writing the query
// file (bench compares the two).
// Sets this large get a candidate stage: below, DTW over every behaviour stays under
// some 130 ms on one thread (bench measured 33 ms at 3,065; linear in the set).
constexpr int kCandidateStageFrom = 12000;

struct LoadOptions {
  bool use_query_file = true;
  // Open (INDEX.candidates, written beside the index when it can be) or build the
  // candidate index when the set has at least this many behaviours.
  int candidates_from = kCandidateStageFrom;
};

// The candidate stage `settings` ask for on `index` (off without a candidate index).
CandidateStage candidate_stage(const LoadedIndex& index, const QuerySettings& settings);
Expected<LoadedIndex> load_index(const Index& index, const RetrievalSettings& settings,
                                 const LoadOptions& options = {});

// Bad input naming `source` when a query (`what`: "take", "example") of `seconds` is
// longer than kMaxQuerySeconds: checked before any resampling.
Status check_query_duration(double seconds, const std::string& source, std::string_view what);
// The same for a take (its first to last sample).
Status check_query_duration(const Take& take);

// Query features (frames x 42 at the index's rate) of a take retargeted onto the
// query skeleton (at least kMinQuerySeconds long).
Expected<FeatureMatrix> take_features(const LoadedIndex& index, const Take& take);
Expected<FeatureMatrix> take_features(const LoadedIndex& index, const std::filesystem::path& take);
// The same from a motion clip, optionally source frames [start, end) of it (an end of
// INT_MAX: to the last frame). `mapping` null: the mapping stored for the clip's
// skeleton, if the index holds that skeleton, else joints by name.
Expected<FeatureMatrix> example_features(const LoadedIndex& index, const std::filesystem::path& clip,
                                         std::optional<std::pair<int, int>> range,
                                         const ReadOptions& read = {},
                                         const JointMapping* mapping = nullptr);

struct QueryHit {
  int rank = 0;  // 1-based
  BehaviorEntry behavior;
  Match match;
};

// Features (an example clip's) against every behaviour.
Expected<std::vector<QueryHit>> run_query(const LoadedIndex& index, const FeatureMatrix& query,
                                          const QuerySettings& settings);

// A puppet take's query model retargeted onto each skeleton group's skeleton (in
// LoadedIndex::groups order), or onto the query skeleton only with `one_skeleton`;
// the groups shared between `threads` threads.
Expected<std::vector<RetrievalModel>> take_models(const LoadedIndex& index, const Take& take,
                                                  bool one_skeleton, int threads = 1);

// A puppet take against the index: take_models, then rank_groups with `settings`.
// `query_features`, when not null, receives take_features(index, take) (for the hits'
// match quality), from the ranking's own retargeting where that was onto the query
// skeleton, so the take is not retargeted a second time; left with no rows when the
// index has no query skeleton to put the take on.
Expected<std::vector<QueryHit>> run_take_query(const LoadedIndex& index, const Take& take,
                                               const QuerySettings& settings,
                                               FeatureMatrix* query_features = nullptr);
Expected<std::vector<QueryHit>> run_take_query(const LoadedIndex& index,
                                               const std::filesystem::path& take,
                                               const QuerySettings& settings);

}  // namespace ps
