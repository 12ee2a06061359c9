// The candidate stage for large sets: DTW (alone or as rank fusion's pose measure)
// ranks exactly (rank.hpp) only the behaviours nearest the query in an embedding,
// found in an approximate nearest-neighbour graph (hnswlib's HNSW), so that a query
// warps a few hundred behaviours of a hundred thousand rather than every one.
//
// The embedding is the behaviour's pose sequence: its feature frames at a fixed
// number of evenly spaced times, so that two embeddings' distance is the root mean
// square distance of the two sequences aligned linearly, which DTW's narrow band
// (5% of the longer length) nearly is. Reduced by PCA (fitted on a sample of the
// set) to a few dozen dimensions. The query's limb weights are not in it: the exact
// ranking applies them. (Embeddings of the subspace, the mean pose and the velocity
// histogram were tried for MSM and DSPM and found too weak: docs/benchmarks.md.)
//
// Deterministic: the sample, the PCA and the graph (built on one thread, a fixed
// seed) depend only on the set and the settings.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"
#include "retrieval/model.hpp"

namespace ps {

struct CandidateSettings {
  int frames = 16;            // of each behaviour in the embedding
  int dims = 48;              // of the reduced embedding
  int graph_degree = 16;      // HNSW's M
  int build_ef = 100;         // HNSW's ef_construction
  int pca_sample = 4096;      // behaviours the reduction is fitted on (evenly spread)
  std::uint64_t seed = 100;   // the graph's level draws

  Status validate() const;  // usage error naming the first bad field
};

// How many candidates a set of `behaviors` keeps: 4%, at least 2,048. At 100,000
// behaviours, bench (two seeds, 20 takes each) recalls 0.95 and 0.995 of the
// exhaustive top 10 with 4,096, 0.91 and 0.92 with 2,048 (docs/benchmarks.md).
int default_candidate_count(int behaviors);

class CandidateIndex {
 public:
  static Expected<std::shared_ptr<const CandidateIndex>> build(const ModelSet& set,
                                                               const CandidateSettings& settings = {});
  ~CandidateIndex();
  CandidateIndex(const CandidateIndex&) = delete;
  CandidateIndex& operator=(const CandidateIndex&) = delete;

  // The index as two files: `path` (what it was built from, `key`, and its embedding's
  // reduction; checksummed) and `path`.graph (hnswlib's graph, whose size and hash
  // `path` holds). Each is written beside itself and renamed over, the graph first,
  // so a failure leaves the old pair or a pair that open() refuses.
  Status write(const std::filesystem::path& path, std::string_view key) const;
  // The index written for `key` over a set of `size` behaviours, or why not:
  // ErrorKind::io when absent or unreadable, bad_input when stale, damaged or cut short.
  static Expected<std::shared_ptr<const CandidateIndex>> open(const std::filesystem::path& path, std::string_view key,
                                                              int size);

  int size() const { return size_; }
  int dims() const { return static_cast<int>(reduce_.cols()); }

  // The `count` behaviours nearest the query's features, ascending by index, as
  // RankOptions::candidates takes them; every behaviour when count >= size(). Safe
  // from several threads at once.
  std::vector<int> nearest(const RetrievalModel& query, int count) const;
  // The same for several query models (a take on each skeleton group): the union.
  std::vector<int> nearest(std::span<const RetrievalModel> queries, int count) const;

  // The same found exhaustively in `set` (the one the index was built from), not
  // through the graph: what the graph approximates (bench measures how well).
  std::vector<int> nearest_exhaustive(const ModelSet& set, const RetrievalModel& query, int count) const;

  // The reduced embedding of behaviour b of `set` or of a query's features (for tests).
  Eigen::VectorXf embed(const ModelSet& set, int b) const;
  Eigen::VectorXf embed(const RetrievalModel& query) const;

 private:
  struct Graph;  // hnswlib's, kept out of this header
  CandidateIndex() = default;
  Eigen::VectorXf reduce(const Eigen::VectorXf& raw) const;

  int size_ = 0;
  int frames_ = 16;
  Eigen::VectorXf raw_mean_;     // of the sample's raw embeddings
  Eigen::MatrixXf reduce_;       // raw x dims, orthonormal columns
  std::unique_ptr<Graph> graph_;
};

}  // namespace ps
