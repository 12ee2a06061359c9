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

// max_reconstruction_error for up to 8 basis columns, one row at a time with fixed-size
// vectors: nothing is allocated, and the 42-long dot products and updates vectorise
// (a blocked matrix product costs more in packing than in arithmetic at these sizes).
double max_error_small(const Eigen::Ref<const FeatureMatrix>& frames, const Eigen::Ref<const Eigen::MatrixXf>& basis,
                       const Eigen::Ref<const Eigen::VectorXf>& mean, const Eigen::VectorXd* weights,
                       double abandon_above) {
  using Vec = Eigen::Matrix<double, kFeatureDims, 1>;
  using Tiny = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 8, 8>;
  const int d = static_cast<int>(basis.cols());
  Eigen::Matrix<double, kFeatureDims, 8> h = Eigen::Matrix<double, kFeatureDims, 8>::Zero();
  h.leftCols(d) = basis.cast<double>();
  const Vec m = mean.cast<double>();
  const double limit = abandon_above * abandon_above;
  Eigen::Matrix<double, kFeatureDims, 8> wh;  // W H, weighted only
  Tiny gram_inverse;
  Vec w;
  if (weights != nullptr) {
    w = *weights;
    wh = w.asDiagonal() * h;
    const Tiny gram = h.leftCols(d).transpose() * wh.leftCols(d);
    gram_inverse = gram.ldlt().solve(Tiny::Identity(d, d));
  }
  double worst = 0.0;
  for (Eigen::Index row = 0; row < frames.rows(); ++row) {
    const Vec e = frames.row(row).transpose().cast<double>() - m;
    // The residual itself rather than |e|^2 - |p|^2, which float bases (orthonormal
    // to ~1e-7 only) would turn into errors of ~1e-3 m for points inside the subspace.
    Vec r = e;
    double err2;
    if (weights == nullptr) {
      for (int j = 0; j < d; ++j) r -= h.col(j).dot(e) * h.col(j);
      err2 = r.squaredNorm();
    } else {
      Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 8, 1> u(d);
      for (int j = 0; j < d; ++j) u(j) = wh.col(j).dot(e);  // H^T W e
      const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 8, 1> coef = gram_inverse * u;
      for (int j = 0; j < d; ++j) r -= coef(j) * h.col(j);
      err2 = r.cwiseAbs2().dot(w);
    }
    worst = std::max(worst, err2);
    if (worst > limit) break;
  }
  return std::sqrt(std::max(0.0, worst));
}

double max_error_general(const Eigen::Ref<const FeatureMatrix>& frames, const Eigen::Ref<const Eigen::MatrixXf>& basis,
                         const Eigen::Ref<const Eigen::VectorXf>& mean, const Eigen::VectorXd* weights,
                         double abandon_above) {
  const Eigen::MatrixXd h = basis.cast<double>();
  const Eigen::RowVectorXd m = mean.transpose().cast<double>();
  const double limit = abandon_above * abandon_above;
  double worst = 0.0;
  constexpr Eigen::Index kChunk = 16;  // rows per step, so abandoning saves work
  for (Eigen::Index first = 0; first < frames.rows(); first += kChunk) {
    const Eigen::Index rows = std::min(kChunk, frames.rows() - first);
    const Eigen::MatrixXd e = frames.middleRows(first, rows).cast<double>().rowwise() - m;
    Eigen::VectorXd err2;
    if (weights == nullptr) {
      const Eigen::MatrixXd r = e - (e * h) * h.transpose();
      err2 = r.rowwise().squaredNorm();
    } else {
      const Eigen::MatrixXd u = (e * weights->asDiagonal()) * h;  // rows x d: H^T W e per row
      const Eigen::MatrixXd g = h.transpose() * weights->asDiagonal() * h;
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(g);
      const Eigen::MatrixXd coef = ldlt.solve(u.transpose());  // d x rows
      const Eigen::MatrixXd r = e - coef.transpose() * h.transpose();
      err2 = r.cwiseAbs2() * *weights;
    }
    worst = std::max(worst, err2.maxCoeff());
    if (worst > limit) break;
  }
  return std::sqrt(std::max(0.0, worst));
}

}  // namespace

double max_reconstruction_error(const Eigen::Ref<const FeatureMatrix>& frames,
                                const Eigen::Ref<const Eigen::MatrixXf>& basis,
                                const Eigen::Ref<const Eigen::VectorXf>& mean,
                                const Eigen::VectorXd* weights, double abandon_above) {
  if (basis.cols() <= 8) return max_error_small(frames, basis, mean, weights, abandon_above);
  return max_error_general(frames, basis, mean, weights, abandon_above);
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
