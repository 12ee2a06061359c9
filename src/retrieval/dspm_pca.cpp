// dspm-pca: the dual subspace projection method (paper section 4.3, eq. 3): the
// largest of the forward errors (K query frames in the behaviour's subspace) and the
// backward errors (K behaviour frames in the query's subspace). The K frames are
// drawn with the settings' seed (the behaviours' when the ModelSet was built), so a
// query reproduces; settings.exact uses every frame of both sides.
#include <algorithm>

#include "retrieval/metric.hpp"
#include "retrieval/subspace_error.hpp"
#include "retrieval/subspace_lanes.hpp"

namespace ps {

namespace {

constexpr int kProbeRows = 8;  // query rows of the batched lower bound

class DspmQuery final : public PreparedQuery {
 public:
  DspmQuery(const RetrievalModel& query, const ModelSet& set, const Eigen::VectorXf* weights,
            const RetrievalSettings& settings)
      : set_(set), exact_(settings.exact), basis_(padded_basis(query.pca, set.subspace_dims())),
        mean_(query.pca.mean) {
    if (exact_) {
      frames_ = query.features;
    } else {
      const auto picks = sample_frames(static_cast<int>(query.features.rows()), settings.samples,
                                       settings.seed);
      frames_.resize(static_cast<Eigen::Index>(picks.size()), kFeatureDims);
      for (std::size_t i = 0; i < picks.size(); ++i) {
        frames_.row(static_cast<Eigen::Index>(i)) = query.features.row(picks[i]);
      }
    }
    if (weights != nullptr) {
      weights_ = *weights;
      weights_d_ = weights->cast<double>();
    }
    probe_ = spread_rows(frames_, mean_, kProbeRows);
    backward_ = prepare_backward(basis_, mean_, weights);
  }

  void lower_bounds(std::span<double> out) const override { lower_bounds_part(out, 0, set_.size()); }
  // The larger of the forward bound and, where the set has its probes, the backward one
  // (DSPM is the larger of the two directions, and the backward one decides most
  // behaviours that cannot enter the top N).
  bool lower_bounds_part(std::span<double> out, int begin, int end) const override {
    forward_lower_bounds(probe_, set_, weights_ptr(), out, begin, end);
    raise_by_backward_bounds(backward_, set_, out, begin, end);
    return true;
  }

  double distance(int b, double abandon_above) const override {
    const int d = set_.subspace_dims();
    const double forward = max_reconstruction_error(
        frames_, set_.bases().middleCols(static_cast<Eigen::Index>(b) * d, d),
        set_.means().col(b), weights_d_ptr(), abandon_above);
    if (forward > abandon_above) return forward;
    const auto backward_frames =
        exact_ ? Eigen::Ref<const FeatureMatrix>(set_.model(b).features)
               : Eigen::Ref<const FeatureMatrix>(
                     set_.sampled().middleRows(set_.sample_begin(b), set_.sample_count(b)));
    const double backward =
        max_reconstruction_error(backward_frames, basis_, mean_, weights_d_ptr(), abandon_above);
    return std::max(forward, backward);
  }

 private:
  const Eigen::VectorXf* weights_ptr() const { return weights_.size() ? &weights_ : nullptr; }
  const Eigen::VectorXd* weights_d_ptr() const { return weights_d_.size() ? &weights_d_ : nullptr; }

  const ModelSet& set_;
  bool exact_;
  FeatureMatrix frames_;
  FeatureMatrix probe_;  // the frames' spread rows for the batched bound
  Eigen::MatrixXf basis_;
  Eigen::VectorXf mean_;
  Eigen::VectorXf weights_;
  Eigen::VectorXd weights_d_;
  BackwardQuery backward_;
};

class DspmPca final : public Metric {
 public:
  explicit DspmPca(const RetrievalSettings& settings) : settings_(settings) {}
  std::string_view name() const override { return "dspm-pca"; }
  double alpha() const override { return settings_.alpha; }
  std::unique_ptr<PreparedQuery> prepare(const RetrievalModel& query, const ModelSet& set,
                                         const Eigen::VectorXf* weights) const override {
    return std::make_unique<DspmQuery>(query, set, weights, settings_);
  }

 private:
  RetrievalSettings settings_;
};

}  // namespace

std::unique_ptr<Metric> make_dspm_pca_metric(const RetrievalSettings& settings) {
  return std::make_unique<DspmPca>(settings);
}

}  // namespace ps
