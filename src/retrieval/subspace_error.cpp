#include "retrieval/subspace_error.hpp"
#include "retrieval/subspace_lanes.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

namespace ps {

namespace {
using Vec42 = Eigen::Matrix<float, kFeatureDims, 1>;
using SmallVec = Eigen::Matrix<float, Eigen::Dynamic, 1, 0, kFeatureDims, 1>;
using SmallMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, 0, kFeatureDims, kFeatureDims>;
}  // namespace

namespace {

// max_reconstruction_error for a basis of Cols (Eigen::Dynamic up to MaxCols) columns:
// with MaxCols fixed, every temporary has a fixed capacity and nothing is allocated.
template <int MaxCols>
double max_error_impl(const Eigen::Ref<const FeatureMatrix>& frames, const Eigen::Ref<const Eigen::MatrixXf>& basis,
                      const Eigen::Ref<const Eigen::VectorXf>& mean, const Eigen::VectorXd* weights,
                      double abandon_above) {
  constexpr int kChunk = 16;  // rows per step, so abandoning saves work
  constexpr int kMaxChunk = MaxCols == Eigen::Dynamic ? Eigen::Dynamic : kChunk;
  using Basis = Eigen::Matrix<double, kFeatureDims, Eigen::Dynamic, 0, kFeatureDims, MaxCols>;
  using Rows = Eigen::Matrix<double, Eigen::Dynamic, kFeatureDims, Eigen::RowMajor, kMaxChunk, kFeatureDims>;
  using Coef = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxChunk, MaxCols>;
  using Gram = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, MaxCols, MaxCols>;
  const Basis h = basis.cast<double>();
  const Eigen::Matrix<double, 1, kFeatureDims> m = mean.transpose().cast<double>();
  const double limit = abandon_above * abandon_above;
  Eigen::LDLT<Gram> ldlt;
  Basis wh;  // W H, weighted only
  if (weights != nullptr) {
    wh = weights->asDiagonal() * h;
    ldlt.compute(h.transpose() * wh);
  }
  double worst = 0.0;
  Rows e, r;
  Coef coef;
  for (Eigen::Index first = 0; first < frames.rows(); first += kChunk) {
    const Eigen::Index rows = std::min<Eigen::Index>(kChunk, frames.rows() - first);
    e = frames.middleRows(first, rows).template cast<double>().rowwise() - m;
    // The residual itself rather than |e|^2 - |p|^2, which float bases (orthonormal
    // to ~1e-7 only) would turn into errors of ~1e-3 m for points inside the subspace.
    if (weights == nullptr) {
      coef.noalias() = e * h;
      r = e;
      r.noalias() -= coef * h.transpose();
      worst = std::max(worst, r.rowwise().squaredNorm().maxCoeff());
    } else {
      coef.noalias() = e * wh;  // rows x d: H^T W e per row
      coef = ldlt.solve(coef.transpose()).transpose();
      r = e;
      r.noalias() -= coef * h.transpose();
      worst = std::max(worst, (r.cwiseAbs2() * *weights).maxCoeff());
    }
    if (worst > limit) break;
  }
  return std::sqrt(std::max(0.0, worst));
}

}  // namespace

double max_reconstruction_error(const Eigen::Ref<const FeatureMatrix>& frames,
                                const Eigen::Ref<const Eigen::MatrixXf>& basis,
                                const Eigen::Ref<const Eigen::VectorXf>& mean,
                                const Eigen::VectorXd* weights, double abandon_above) {
  if (basis.cols() <= 8) return max_error_impl<8>(frames, basis, mean, weights, abandon_above);
  return max_error_impl<Eigen::Dynamic>(frames, basis, mean, weights, abandon_above);
}

FeatureMatrix spread_rows(const Eigen::Ref<const FeatureMatrix>& frames,
                          const Eigen::Ref<const Eigen::VectorXf>& mean, int count) {
  const Eigen::Index rows = frames.rows();
  const Eigen::Index take = std::min<Eigen::Index>(count, rows);
  FeatureMatrix out(take, frames.cols());
  if (take == 0) return out;
  // Distance of each row to the nearest chosen row (the mean counts as chosen first).
  Eigen::VectorXf nearest = (frames.rowwise() - mean.transpose()).rowwise().squaredNorm();
  for (Eigen::Index t = 0; t < take; ++t) {
    Eigen::Index pick = 0;
    nearest.maxCoeff(&pick);
    out.row(t) = frames.row(pick);
    nearest = nearest.cwiseMin((frames.rowwise() - frames.row(pick)).rowwise().squaredNorm());
  }
  return out;
}

void forward_lower_bounds(const Eigen::Ref<const FeatureMatrix>& probe, const ModelSet& set,
                          const Eigen::VectorXf* weights, std::span<double> out, int begin, int end) {
  const int n = end < 0 ? set.size() : std::min(end, set.size());
  const int d = set.subspace_dims();
  const Eigen::Index s = probe.rows();
  if (begin >= n) return;
  std::fill(out.begin() + begin, out.begin() + n, 0.0);
  if (s == 0) return;
  const Eigen::VectorXf w = weights ? *weights : Eigen::VectorXf::Ones(kFeatureDims);
  const float wmax = w.maxCoeff();
  const float wmin = w.minCoeff();
  // Rows centred at their own mean keep the float terms small (the projection is
  // shift-invariant once the behaviour's mean is subtracted below).
  const Eigen::RowVectorXf pm = probe.colwise().mean();
  const FeatureMatrix centred = probe.rowwise() - pm;
  const FeatureMatrix r = centred * w.asDiagonal();  // W x~
  const Eigen::VectorXf self = centred.cwiseProduct(r).rowwise().sum();  // ||x~||_w^2
  const Eigen::VectorXf rpm = r * pm.transpose();                      // (W x~) . pm
  const Eigen::VectorXf rnorm = r.rowwise().norm();
  if (set.has_lane_bases()) {
    ForwardProbe lanes;
    lanes.rows = static_cast<int>(s);
    const Eigen::Matrix<float, Eigen::Dynamic, kFeatureDims, Eigen::RowMajor> rows = r;
    lanes.r.assign(rows.data(), rows.data() + rows.size());
    lanes.self.assign(self.data(), self.data() + s);
    lanes.rpm.assign(rpm.data(), rpm.data() + s);
    lanes.rnorm.assign(rnorm.data(), rnorm.data() + s);
    for (int k = 0; k < kFeatureDims; ++k) {
      lanes.mean[k] = pm(k);
      lanes.w[k] = w(k);
    }
    lanes.mean_norm = pm.norm();
    lanes.weighted = weights != nullptr;
    lanes.tolerance_scale = weights != nullptr ? wmax / wmin : 1.0f;
    if (forward_lower_bounds_lanes(lanes, set, out, begin, n)) return;
  }
  constexpr int kChunk = 128;  // behaviours per product, so its output stays in cache
  Eigen::MatrixXf proj, dot;
  for (int first = begin; first < n; first += kChunk) {
    const int count = std::min(kChunk, n - first);
    proj.noalias() = r * set.bases().middleCols(static_cast<Eigen::Index>(first) * d,
                                                static_cast<Eigen::Index>(count) * d);
    dot.noalias() = r * set.means().middleCols(first, count);
    for (int c = 0; c < count; ++c) {
      const int b = first + c;
      const auto h = set.bases().middleCols(static_cast<Eigen::Index>(b) * d, d);
      const Vec42 delta = pm.transpose() - set.means().col(b);  // x - m_b = x~ + delta
      const Vec42 wdelta = w.cwiseProduct(delta);
      const SmallVec a = h.transpose() * wdelta;
      const float dd = delta.dot(wdelta);
      SmallMat ginv;
      if (weights != nullptr) {
        const Eigen::MatrixXd g = (h.transpose() * w.asDiagonal() * h).cast<double>();
        ginv = g.ldlt().solve(Eigen::MatrixXd::Identity(d, d)).cast<float>();
      }
      const float mnorm = set.means().col(b).norm() + pm.norm();
      float best = 0.0f;
      for (Eigen::Index row = 0; row < s; ++row) {
        SmallVec u(d);
        for (int j = 0; j < d; ++j) u(j) = proj(row, static_cast<Eigen::Index>(c) * d + j) + a(j);
        const float n2 = self(row) + 2.0f * (rpm(row) - dot(row, c)) + dd;
        const float quad = weights ? u.dot(ginv * u) : u.squaredNorm();
        // Rounding margin: 42-term float dot products err by at most ~42 eps of the
        // magnitudes involved; the weighted solve adds the weights' spread.
        float tol = 1e-5f * (self(row) + 2.0f * rnorm(row) * mnorm + dd + quad);
        if (weights != nullptr) tol *= wmax / wmin;
        best = std::max(best, n2 - quad - tol);
      }
      out[static_cast<std::size_t>(b)] = std::sqrt(static_cast<double>(std::max(best, 0.0f)));
    }
  }
}

Eigen::MatrixXf padded_basis(const PcaModel& pca, int d) {
  Eigen::MatrixXf basis = Eigen::MatrixXf::Zero(pca.dims(), d);
  const int k = std::min(d, pca.components());
  basis.leftCols(k) = pca.basis.leftCols(k);
  return basis;
}

}  // namespace ps
