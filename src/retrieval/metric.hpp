// The metric interface: each metric (one file each: dtw.cpp, sm_pca.cpp, msm.cpp,
// dspm_pca.cpp; gplvm_metrics.cpp holds sm-gplvm and dspm-gplvm) prepares a query
// against a ModelSet once, then answers a cheap lower
// bound for every behaviour and the exact distance of one behaviour (with early
// abandoning). rank() uses the bounds to skip behaviours that cannot enter the top N.
// Distances are lower-is-better, non-negative, and 0 for identical motion under the
// PCA metrics and DTW (the GP-LVM ones are shifted log probabilities, see there).
//
// Weights (optional, 42 positive entries, one per feature dimension) turn every
// Euclidean quantity into a weighted one, ||v||_w^2 = sum_i w_i v_i^2. For the subspace
// methods this equals scaling every feature dimension by sqrt(w_i) on both sides and
// projecting onto the scaled subspace (a weighted least-squares reconstruction:
// coefficients (H^T W H)^-1 H^T W (x - mean)), so with all weights 1 it is exactly
// eq. 1. MSM measures the canonical angles of the two sqrt(w)-scaled subspaces.
#pragma once

#include <memory>
#include <span>
#include <string_view>

#include <Eigen/Core>

#include "core/error.hpp"
#include "retrieval/model.hpp"
#include "retrieval/settings.hpp"

namespace ps {

class PreparedQuery {
 public:
  virtual ~PreparedQuery() = default;
  // A lower bound on distance(b) for every behaviour b (out.size() == set size).
  virtual void lower_bounds(std::span<double> out) const = 0;
  // The same for behaviours [begin, end) only, into out[begin, end) (out spans the whole
  // set), so that rank() can split the work between threads; safe to call for
  // disjoint ranges at once. Returns false, doing nothing, when the metric can only
  // compute every bound in one go.
  virtual bool lower_bounds_part(std::span<double> /*out*/, int /*begin*/, int /*end*/) const { return false; }
  // The exact distance; once it is sure to exceed abandon_above it may stop early and
  // return any value above abandon_above. Safe to call from several threads at once.
  virtual double distance(int b, double abandon_above) const = 0;
};

class Metric;

// A metric made of two others fused by ranks (rank_fusion.cpp): rank_groups ranks by
// each part over every group, then fuses, so that ranks are the whole set's.
struct FusedParts {
  const Metric* pose = nullptr;
  const Metric* move = nullptr;
  int k = 10;
  double move_weight = 1.0;  // of the movement measure's 1 / (k + rank)
  // The fused distance of a behaviour at these ranks (1-based).
  double distance(int pose_rank, int move_rank) const;
};

class Metric {
 public:
  virtual ~Metric() = default;
  // Non-null for a fused metric.
  virtual const FusedParts* fused() const { return nullptr; }
  virtual std::string_view name() const = 0;
  // alpha of eq. 9 for this metric's distance unit.
  virtual double alpha() const = 0;
  // Whether the set holds what this metric needs (the GP-LVM metrics need a model per
  // behaviour); rank() calls it before prepare().
  virtual Status check(const ModelSet& set) const {
    static_cast<void>(set);
    return ok();
  }
  // `weights` is null or 42 positive finite entries (checked by rank()). The query and
  // the set must outlive the result.
  virtual std::unique_ptr<PreparedQuery> prepare(const RetrievalModel& query, const ModelSet& set,
                                                 const Eigen::VectorXf* weights) const = 0;
  // The same when rank() ranks only `candidates` (ascending; RankOptions::candidates;
  // empty: every behaviour) on `threads` threads: only their bounds and distances will
  // be asked for. A metric that ranks the set itself while preparing (rank fusion)
  // ranks its pose measure among them and its movement measure over every behaviour.
  virtual std::unique_ptr<PreparedQuery> prepare_among(const RetrievalModel& query, const ModelSet& set,
                                                       const Eigen::VectorXf* weights,
                                                       std::span<const int> candidates, int threads) const {
    static_cast<void>(candidates);
    static_cast<void>(threads);
    return prepare(query, set, weights);
  }
};

// A metric by its stable name (settings.hpp); usage error for an unknown name.
Expected<std::unique_ptr<Metric>> make_metric(std::string_view name,
                                              const RetrievalSettings& settings);

std::unique_ptr<Metric> make_dtw_metric(const RetrievalSettings& settings);
std::unique_ptr<Metric> make_sm_pca_metric(const RetrievalSettings& settings);
std::unique_ptr<Metric> make_msm_metric(const RetrievalSettings& settings);
std::unique_ptr<Metric> make_dspm_pca_metric(const RetrievalSettings& settings);
std::unique_ptr<Metric> make_sm_gplvm_metric(const RetrievalSettings& settings);
std::unique_ptr<Metric> make_dspm_gplvm_metric(const RetrievalSettings& settings);
// "fuse-dtw-msm", "fuse-dspm-msm" (rank_fusion.cpp); null for another name.
std::unique_ptr<Metric> make_fused_metric(std::string_view name, const RetrievalSettings& settings);

}  // namespace ps
