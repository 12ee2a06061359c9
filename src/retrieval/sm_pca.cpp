// sm-pca: the subspace method with anomaly detection (paper section 4.2, eq. 1, 2):
// the largest reconstruction error of any query frame in the behaviour's subspace.
// Every query frame counts (the paper samples only for DSPM).
#include "retrieval/metric.hpp"
#include "retrieval/subspace_error.hpp"

namespace ps {

namespace {

constexpr int kProbeRows = 8;  // query rows of the batched lower bound

class SmQuery final : public PreparedQuery {
 public:
  SmQuery(const RetrievalModel& query, const ModelSet& set, const Eigen::VectorXf* weights)
      : set_(set), frames_(query.features),
        probe_(spread_rows(query.features, query.pca.mean, kProbeRows)) {
    if (weights != nullptr) {
      weights_ = *weights;
      weights_d_ = weights->cast<double>();
    }
  }

  void lower_bounds(std::span<double> out) const override {
    forward_lower_bounds(probe_, set_, weights_.size() ? &weights_ : nullptr, out);
  }
  bool lower_bounds_part(std::span<double> out, int begin, int end) const override {
    forward_lower_bounds(probe_, set_, weights_.size() ? &weights_ : nullptr, out, begin, end);
    return true;
  }

  double distance(int b, double abandon_above) const override {
    const int d = set_.subspace_dims();
    return max_reconstruction_error(frames_,
                                    set_.bases().middleCols(static_cast<Eigen::Index>(b) * d, d),
                                    set_.means().col(b), weights_d_.size() ? &weights_d_ : nullptr,
                                    abandon_above);
  }

 private:
  const ModelSet& set_;
  const FeatureMatrix& frames_;
  FeatureMatrix probe_;
  Eigen::VectorXf weights_;
  Eigen::VectorXd weights_d_;
};

class SmPca final : public Metric {
 public:
  explicit SmPca(const RetrievalSettings& settings) : alpha_(settings.alpha) {}
  std::string_view name() const override { return "sm-pca"; }
  double alpha() const override { return alpha_; }
  std::unique_ptr<PreparedQuery> prepare(const RetrievalModel& query, const ModelSet& set,
                                         const Eigen::VectorXf* weights) const override {
    return std::make_unique<SmQuery>(query, set, weights);
  }

 private:
  double alpha_;
};

}  // namespace

std::unique_ptr<Metric> make_sm_pca_metric(const RetrievalSettings& settings) {
  return std::make_unique<SmPca>(settings);
}

}  // namespace ps
