// sm-gplvm and dspm-gplvm (paper section 4.4): eq. 2 and 3 with the GP-LVM error of
// eq. 6 (the smallest negative log predictive probability over a model's learned
// latent points) in place of the PCA reconstruction error. SM uses every query frame
// in each behaviour's model; DSPM adds the backward direction, each behaviour's K
// sampled frames in a GP-LVM of the query trained here on its K sampled frames.
//
// Eq. 6 is a log density in nats and can be negative (D/2 log(2 pi sigma^2) with
// sigma ~ 1 cm is about -150). rank() combines distances with Jvh as exp(-alpha D^2),
// which needs D >= 0, so every error is shifted by the same constant within a query:
// the smallest D/2 log(2 pi sigma_i^2) of any point of any model involved (the set's
// and the query's). A constant shift leaves the ranking by D unchanged.
//
// Weights (metric.hpp) weigh the squared distance |x - m_i|^2 of eq. 5 per dimension.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "retrieval/metric.hpp"
#include "retrieval/subspace_error.hpp"

namespace ps {

namespace {

constexpr int kProbeRows = 8;  // query rows of the lower bound (spread_rows)

// max over the rows of `frames` of (eq. 6 error - shift); stops once above abandon_above.
double max_gplvm_error(const Eigen::Ref<const FeatureMatrix>& frames, const GplvmModel& model,
                       const Eigen::VectorXd* weights, double shift, double abandon_above) {
  const Eigen::MatrixXd wm = weights ? Eigen::MatrixXd(model.means * weights->asDiagonal()) : model.means;
  const Eigen::VectorXd mnorm = model.means.cwiseProduct(wm).rowwise().sum();  // |m_i|_w^2
  double worst = 0.0;
  constexpr Eigen::Index kChunk = 16;  // rows per step, so abandoning saves work
  for (Eigen::Index first = 0; first < frames.rows(); first += kChunk) {
    const Eigen::Index rows = std::min(kChunk, frames.rows() - first);
    const Eigen::MatrixXd x = frames.middleRows(first, rows).cast<double>();
    const Eigen::VectorXd xnorm = weights ? Eigen::VectorXd(x.cwiseAbs2() * *weights)
                                          : Eigen::VectorXd(x.rowwise().squaredNorm());
    Eigen::MatrixXd dist2 = -2.0 * x * wm.transpose();  // rows x N
    dist2.colwise() += xnorm;
    dist2.rowwise() += mnorm.transpose();
    const Eigen::MatrixXd e =
        (dist2.cwiseMax(0.0) * model.inv_two_var.asDiagonal()).rowwise() + model.log_norm.transpose();
    worst = std::max(worst, e.rowwise().minCoeff().maxCoeff() - shift);
    if (worst > abandon_above) break;
  }
  return std::max(worst, 0.0);
}

FeatureMatrix rows_of(const FeatureMatrix& features, const std::vector<int>& picks) {
  FeatureMatrix out(static_cast<Eigen::Index>(picks.size()), features.cols());
  for (std::size_t i = 0; i < picks.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = features.row(picks[i]);
  return out;
}

class GplvmQuery final : public PreparedQuery {
 public:
  GplvmQuery(const RetrievalModel& query, const ModelSet& set, const Eigen::VectorXf* weights,
             const RetrievalSettings& settings, bool dual)
      : set_(set), dual_(dual), exact_(settings.exact) {
    if (weights != nullptr) weights_ = weights->cast<double>();
    shift_ = set.min_gplvm_log_norm();
    std::vector<int> picks;
    if (dual_ && !exact_) {
      picks = sample_frames(static_cast<int>(query.features.rows()), settings.samples, settings.seed);
      frames_ = rows_of(query.features, picks);
    } else {
      frames_ = query.features;  // SM uses every query frame (eq. 2)
    }
    if (dual_) {
      // The query's own GP-LVM, on the K forward frames (--exact: on as many evenly
      // spaced frames as a behaviour's model).
      if (exact_) picks = gplvm_training_frames(static_cast<int>(query.features.rows()), settings.gplvm.frames);
      auto params = train_gplvm(query.features, picks, settings.gplvm);
      if (params) {
        auto model = build_gplvm_model(query.features, *params);
        if (model) {
          query_model_ = std::move(*model);
          shift_ = std::min(shift_, query_model_->log_norm.minCoeff());
        }
      }
    }
    probe_ = spread_rows(frames_, query.pca.mean, kProbeRows);
  }

  void lower_bounds(std::span<double> out) const override {
    // The forward error of a few query frames is at most the forward maximum.
    for (int b = 0; b < set_.size(); ++b) {
      const auto& model = set_.model(b).gplvm;
      out[static_cast<std::size_t>(b)] =
          model ? max_gplvm_error(probe_, *model, weights_ptr(), shift_, std::numeric_limits<double>::infinity())
                : 0.0;
    }
  }

  double distance(int b, double abandon_above) const override {
    // check() refuses such a set; a caller that skipped it gets nothing ranked.
    if (!set_.model(b).gplvm) return std::numeric_limits<double>::infinity();
    const double forward =
        max_gplvm_error(frames_, *set_.model(b).gplvm, weights_ptr(), shift_, abandon_above);
    if (!dual_ || forward > abandon_above) return forward;
    // Without a query model (training failed) nothing can be ranked.
    if (!query_model_) return std::numeric_limits<double>::infinity();
    const auto backward_frames =
        exact_ ? Eigen::Ref<const FeatureMatrix>(set_.model(b).features)
               : Eigen::Ref<const FeatureMatrix>(
                     set_.sampled().middleRows(set_.sample_begin(b), set_.sample_count(b)));
    const double backward =
        max_gplvm_error(backward_frames, *query_model_, weights_ptr(), shift_, abandon_above);
    return std::max(forward, backward);
  }

 private:
  const Eigen::VectorXd* weights_ptr() const { return weights_.size() ? &weights_ : nullptr; }

  const ModelSet& set_;
  bool dual_;
  bool exact_;
  double shift_ = 0;
  FeatureMatrix frames_, probe_;
  std::optional<GplvmModel> query_model_;
  Eigen::VectorXd weights_;
};

class GplvmMetric final : public Metric {
 public:
  GplvmMetric(const RetrievalSettings& settings, bool dual) : settings_(settings), dual_(dual) {}
  std::string_view name() const override { return dual_ ? "dspm-gplvm" : "sm-gplvm"; }
  double alpha() const override { return settings_.gplvm_alpha; }
  Status check(const ModelSet& set) const override {
    if (set.missing_gplvm() == 0) return ok();
    return make_error(ErrorKind::unsupported,
                      "{} needs a GP-LVM model of every behaviour, but {} of {} have none: "
                      "re-import with --gplvm",
                      name(), set.missing_gplvm(), set.size());
  }
  std::unique_ptr<PreparedQuery> prepare(const RetrievalModel& query, const ModelSet& set,
                                         const Eigen::VectorXf* weights) const override {
    return std::make_unique<GplvmQuery>(query, set, weights, settings_, dual_);
  }

 private:
  RetrievalSettings settings_;
  bool dual_;
};

}  // namespace

std::unique_ptr<Metric> make_sm_gplvm_metric(const RetrievalSettings& settings) {
  return std::make_unique<GplvmMetric>(settings, false);
}

std::unique_ptr<Metric> make_dspm_gplvm_metric(const RetrievalSettings& settings) {
  return std::make_unique<GplvmMetric>(settings, true);
}

}  // namespace ps
