// What retrieval keeps per behaviour (and per query): features, PCA subspace and
// joint velocity histogram; and ModelSet, many of them laid out for batched
// evaluation (all bases in one matrix, every behaviour's K sampled frames in one
// matrix, histograms normalised once).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"
#include "features/body_features.hpp"
#include "math/pca.hpp"
#include "retrieval/gplvm.hpp"
#include "retrieval/settings.hpp"

namespace ps {

struct RetrievalModel {
  FeatureMatrix features;              // frames x 42, metres, at the index frame rate
  PcaModel pca;                        // at least the subspace dimensions used
  Eigen::VectorXf velocity_histogram;  // 42 (eq. 7)
  // The behaviour's GP-LVM (eq. 5, 6), when the index has one; the GP-LVM metrics
  // need it for every behaviour of a set (a query's is trained by the metric).
  std::shared_ptr<const GplvmModel> gplvm;
};

// PCA with `components` components and the histogram of `features` (frames x 42).
RetrievalModel make_model(FeatureMatrix features, int components = 10);

// Shapes agree (42 columns, at least one frame, finite values); `what` names the
// model in the error.
Status check_model(const RetrievalModel& model, std::string_view what);

// `count` distinct frame indices of [0, frames), ascending, drawn with a portable
// generator (splitmix64 + partial Fisher-Yates) so results do not depend on the
// standard library; every frame when frames <= count.
std::vector<int> sample_frames(int frames, int count, std::uint64_t seed);

// Behaviour b as a set keeps it: views into the set's arrays, valid while the set is.
struct ModelView {
  Eigen::Map<const FeatureMatrix> features;            // frames x 42
  Eigen::Map<const Eigen::VectorXf> mean;              // its PCA mean, 42
  Eigen::Map<const Eigen::VectorXf> velocity_histogram;  // 42
  const GplvmModel* gplvm = nullptr;                   // none without
};

// Every array of a ModelSet, as ModelSet::arrays() shows them and ModelSet::view()
// takes them (a precomputed query file maps them, app/query_file.hpp); layouts as the
// accessors below describe.
struct ModelSetArrays {
  int size = 0;
  int dims = 5;
  int samples = 50;
  std::uint64_t seed = 0;
  std::span<const float> bases, means, histograms, roots;  // 42 x size*d, 42 x size (x3)
  std::span<const float> lane_bases, lane_probes;          // empty for d > kMaxLaneDims
  std::span<const float> sampled;                          // rows x 42, row-major
  std::span<const std::int32_t> sample_offsets;            // size + 1
  std::span<const std::int32_t> ranks;                     // size
  std::span<const float> features;                         // all frames x 42, row-major
  std::span<const std::int64_t> feature_offsets;           // size + 1, in frames
};

class ModelSet {
 public:
  // Takes the models; fails on a malformed one (naming its position). Their features,
  // PCA bases, means and histograms move into the set's arrays.
  static Expected<ModelSet> build(std::vector<RetrievalModel> models,
                                  const RetrievalSettings& settings);
  // A set over arrays kept alive by `owner` (a mapped file), without GP-LVM models;
  // checks that the shapes and offsets agree (not the values: `owner` vouches for
  // those), so that no accessor reads outside them.
  static Expected<ModelSet> view(const ModelSetArrays& arrays, std::shared_ptr<const void> owner);
  ModelSetArrays arrays() const;

  int size() const { return size_; }
  int subspace_dims() const { return dims_; }
  int samples() const { return samples_; }
  std::uint64_t seed() const { return seed_; }
  ModelView model(int b) const;
  // Behaviour b as a query (its features, subspace from bases(), mean and histogram).
  RetrievalModel as_query(int b) const;
  // How many behaviours have no GP-LVM model (0: the GP-LVM metrics can run).
  int missing_gplvm() const { return missing_gplvm_; }
  // The smallest D/2 log(2 pi sigma^2) of any behaviour's GP-LVM point (0 without).
  double min_gplvm_log_norm() const { return min_gplvm_log_norm_; }

  // 42 x size*d: behaviour b's first d principal directions at columns [b*d, b*d+d)
  // (zero columns when it has fewer).
  Eigen::Map<const Eigen::MatrixXf> bases() const {
    return {a_.bases.data(), kFeatureDims, static_cast<Eigen::Index>(size_) * dims_};
  }
  // How many of behaviour b's d basis columns are real (the rest are zero).
  int rank(int b) const { return a_.ranks[static_cast<std::size_t>(b)]; }
  Eigen::Map<const Eigen::MatrixXf> means() const { return {a_.means.data(), kFeatureDims, size_}; }  // 42 x size
  // The bases again, interleaved so that one SIMD register holds the same entry of
  // kLanes behaviours (metrics that work on many behaviours at once): block g holds
  // behaviours [g * kLanes, g * kLanes + kLanes), entry (k, j) of behaviour
  // g * kLanes + l at lane_bases(g)[(k * d + j) * kLanes + l]; zero for missing columns
  // and behaviours. Only built when d <= kMaxLaneDims.
  static constexpr int kLanes = 8;
  static constexpr int kMaxLaneDims = 8;
  bool has_lane_bases() const { return !a_.lane_bases.empty(); }
  std::size_t lane_bases_floats() const { return a_.lane_bases.size() + a_.lane_probes.size(); }
  int lane_blocks() const { return (size() + kLanes - 1) / kLanes; }
  const float* lane_bases(int block) const {
    return a_.lane_bases.data() + static_cast<std::size_t>(block) * kFeatureDims * dims_ * kLanes;
  }
  // With the lane bases: kBackwardProbes of each behaviour's sampled frames, spread far
  // apart (spread_rows), for a lower bound on DSPM's backward direction; row p, entry
  // k of behaviour g * kLanes + l at lane_probes(g)[(p * 42 + k) * kLanes + l].
  static constexpr int kBackwardProbes = 4;
  const float* lane_probes(int block) const {
    return a_.lane_probes.data() + static_cast<std::size_t>(block) * kBackwardProbes * kFeatureDims * kLanes;
  }
  // Every behaviour's K sampled frames, contiguous: rows [sample_begin(b), +count).
  Eigen::Map<const FeatureMatrix> sampled() const {
    return {a_.sampled.data(), static_cast<Eigen::Index>(a_.sampled.size() / kFeatureDims), kFeatureDims};
  }
  int sample_begin(int b) const { return a_.sample_offsets[static_cast<std::size_t>(b)]; }
  int sample_count(int b) const {
    return a_.sample_offsets[static_cast<std::size_t>(b) + 1] - sample_begin(b);
  }
  // 42 x size, raw, and their square roots; float, as the models keep them.
  Eigen::Map<const Eigen::MatrixXf> histograms() const { return {a_.histograms.data(), kFeatureDims, size_}; }
  Eigen::Map<const Eigen::MatrixXf> histogram_roots() const { return {a_.roots.data(), kFeatureDims, size_}; }

 private:
  struct Built;  // what build() owns
  std::shared_ptr<const void> owner_;  // keeps a_'s arrays alive; shared by copies
  ModelSetArrays a_;
  int size_ = 0;
  int dims_ = 5;
  int samples_ = 50;
  std::uint64_t seed_ = 0;
  std::vector<std::shared_ptr<const GplvmModel>> gplvm_;  // empty or one per behaviour
  int missing_gplvm_ = 0;
  double min_gplvm_log_norm_ = 0;
};

// Seed of behaviour b's draw, so each behaviour's K frames differ from the others'.
std::uint64_t behaviour_seed(std::uint64_t seed, int b);

}  // namespace ps
