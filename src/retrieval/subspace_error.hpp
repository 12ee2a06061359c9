// Reconstruction errors in a PCA subspace (eq. 1), shared by SM, DSPM and the
// reference implementations: the exact (double) maximum over a set of frames, and the
// batched float lower bound over every behaviour of a ModelSet.
#pragma once

#include <span>

#include <Eigen/Core>

#include "retrieval/model.hpp"

namespace ps {

// Exact max over the rows of `frames` of Err(H, x) (eq. 1), weighted when `weights`
// is non-null (weighted least squares, see metric.hpp). `basis` is 42 x d (zero
// columns allowed), `mean` 42. Returns early with a value above abandon_above once
// one row exceeds it.
double max_reconstruction_error(const Eigen::Ref<const FeatureMatrix>& frames,
                                const Eigen::Ref<const Eigen::MatrixXf>& basis,
                                const Eigen::Ref<const Eigen::VectorXf>& mean,
                                const Eigen::VectorXd* weights, double abandon_above);

// Up to `count` rows of `frames` spread far apart (farthest-point order starting from
// the row farthest from `mean`): the maximum error over them bounds the maximum
// over all rows from below, and spread rows make that bound tight.
FeatureMatrix spread_rows(const Eigen::Ref<const FeatureMatrix>& frames,
                          const Eigen::Ref<const Eigen::VectorXf>& mean, int count);

// For every behaviour b in [begin, end) (end < 0: to the last): a lower bound on max
// over the rows of `probe` of Err(H_b, x) into out[b], computed in float with one
// matrix product over all bases, minus a rounding margin.
void forward_lower_bounds(const Eigen::Ref<const FeatureMatrix>& probe, const ModelSet& set,
                          const Eigen::VectorXf* weights, std::span<double> out, int begin = 0,
                          int end = -1);

// Query subspace padded to d columns (zero columns when the query has fewer).
Eigen::MatrixXf padded_basis(const PcaModel& pca, int d);

}  // namespace ps
