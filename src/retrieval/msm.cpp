// msm: the mutual subspace method (paper section 5): the squared cosine of the first
// canonical angle between the query's and the behaviour's d-dimensional subspaces is
// the largest eigenvalue of H^T Q Q^T H; the distance is 1 minus it, in [0, 1].
//
// The lower bounds come from one product Q^T [H_1 ... H_n] over all bases and, per
// behaviour, an upper bound on the largest eigenvalue of the small matrix from its
// trace and Frobenius norm; the exact eigenvalue is only solved for candidates.
#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "retrieval/metric.hpp"
#include "retrieval/subspace_error.hpp"

namespace ps {

namespace {

using SmallMatD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kFeatureDims, kFeatureDims>;
using SmallMatF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, 0, kFeatureDims, kFeatureDims>;

// Upper bound on the largest eigenvalue of a symmetric positive semi-definite n x n
// matrix with trace `trace` and squared Frobenius norm `frob2` (Wolkowicz-Styan).
double largest_eigenvalue_bound(double trace, double frob2, int n) {
  const double t = trace / n;
  const double spread = std::sqrt(std::max(0.0, (n - 1) * (frob2 / n - t * t)));
  return std::min(trace, t + spread);
}

// Orthonormal basis of the column span (thin Householder QR).
Eigen::MatrixXd orthonormal(const Eigen::MatrixXd& basis) {
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(basis);
  return qr.householderQ() * Eigen::MatrixXd::Identity(basis.rows(), basis.cols());
}

// The distance is the smallest eigenvalue of N = I - M (M's eigenvalues are at most 1).
// For positive definite N, 1 / trace(N^-1) = 1 / sum(1 / mu_i) is at most mu_min, and
// tight when one canonical angle is much smaller than the rest, the case that matters
// near the top of a ranking. trace(N^-1) = |L^-1|_F^2 for N = L L^T. The shift and the
// margin cover M's float rounding (entries off by ~1e-6).
double smallest_eigenvalue_bound(const SmallMatF& m) {
  constexpr double kShift = 1e-5, kMargin = 2e-5;
  constexpr int kMax = 8;  // plain loops for the usual 5 x 5 (Eigen's overhead dominates)
  const int n = static_cast<int>(m.rows());
  if (n > kMax) return 0.0;
  double l[kMax][kMax] = {};
  for (int j = 0; j < n; ++j) {  // Cholesky of N = (1 + shift) I - M, column by column
    double diag = (1.0 + kShift) - static_cast<double>(m(j, j));
    for (int k = 0; k < j; ++k) diag -= l[j][k] * l[j][k];
    if (!(diag > 0)) return 0.0;
    l[j][j] = std::sqrt(diag);
    for (int i = j + 1; i < n; ++i) {
      double v = -static_cast<double>(m(i, j));
      for (int k = 0; k < j; ++k) v -= l[i][k] * l[j][k];
      l[i][j] = v / l[j][j];
    }
  }
  double trace_inverse = 0.0;  // |L^-1|_F^2, one column of L^-1 at a time
  for (int c = 0; c < n; ++c) {
    double x[kMax] = {};
    for (int i = c; i < n; ++i) {
      double v = i == c ? 1.0 : 0.0;
      for (int k = c; k < i; ++k) v -= l[i][k] * x[k];
      x[i] = v / l[i][i];
      trace_inverse += x[i] * x[i];
    }
  }
  return std::max(0.0, 1.0 / trace_inverse - kShift - kMargin);
}

class MsmQuery final : public PreparedQuery {
 public:
  MsmQuery(const RetrievalModel& query, const ModelSet& set, const Eigen::VectorXf* weights)
      : set_(set) {
    const int k = std::min(set.subspace_dims(), query.pca.components());
    Eigen::MatrixXd q = query.pca.basis.leftCols(k).cast<double>();
    if (weights != nullptr) {
      root_ = weights->cast<double>().cwiseSqrt();
      q = root_.asDiagonal() * q;
    }
    q = orthonormal(q);
    query_ = q;
  }

  void lower_bounds(std::span<double> out) const override { lower_bounds_part(out, 0, set_.size()); }

  bool lower_bounds_part(std::span<double> out, int begin, int end) const override {
    const int d = set_.subspace_dims();
    const Eigen::MatrixXf qt = query_.transpose().cast<float>();  // k x 42
    const Eigen::VectorXf root = root_.size() ? Eigen::VectorXf(root_.cast<float>())
                                              : Eigen::VectorXf::Ones(kFeatureDims);
    constexpr int kChunk = 512;
    Eigen::MatrixXf a;
    for (int first = begin; first < end; first += kChunk) {
      const int count = std::min(kChunk, end - first);
      const auto h = set_.bases().middleCols(static_cast<Eigen::Index>(first) * d,
                                             static_cast<Eigen::Index>(count) * d);
      if (root_.size()) {
        a.noalias() = (qt * root.asDiagonal()) * h;
      } else {
        a.noalias() = qt * h;
      }
      for (int c = 0; c < count; ++c) {
        const int b = first + c;
        const int kb = set_.rank(b);
        SmallMatF block = a.middleCols(static_cast<Eigen::Index>(c) * d, kb);  // Q^T W^1/2 H_b
        if (root_.size()) {
          // Whiten by the scaled basis' Gram matrix so its columns are orthonormal.
          const auto hb = set_.bases().middleCols(static_cast<Eigen::Index>(b) * d, kb);
          const SmallMatD g = (hb.transpose() * root.cwiseAbs2().asDiagonal() * hb).cast<double>();
          const Eigen::LLT<SmallMatD> llt(g);
          SmallMatD c2 = block.cast<double>();
          c2 = llt.matrixU().solve<Eigen::OnTheRight>(c2);
          block = c2.cast<float>();
        }
        const SmallMatF m = block.transpose() * block;
        const double trace = m.trace();
        const double frob2 = m.squaredNorm();
        const double bound = kb ? largest_eigenvalue_bound(trace, frob2, kb) : 0.0;
        // Float rounding margin (the eigenvalue is at most 1).
        double lower = std::max(0.0, 1.0 - std::min(1.0, bound + 1e-4));
        if (kb > 0) lower = std::max(lower, smallest_eigenvalue_bound(m));
        out[static_cast<std::size_t>(b)] = lower;
      }
    }
    return true;
  }

  double distance(int b, double /*abandon_above*/) const override {
    const int d = set_.subspace_dims();
    const int kb = set_.rank(b);
    if (kb == 0 || query_.cols() == 0) return 1.0;
    SmallMatD h = set_.bases().middleCols(static_cast<Eigen::Index>(b) * d, kb).cast<double>();
    if (root_.size()) h = root_.asDiagonal() * h;
    // Re-orthonormalised in double: 1 - cos^2 near a perfect match is small, and the
    // float bases' ~1e-7 departure from orthonormality would dominate it.
    const SmallMatD c = query_.transpose() * orthonormal(h);
    const SmallMatD m = c.transpose() * c;
    const Eigen::SelfAdjointEigenSolver<SmallMatD> solver(m, Eigen::EigenvaluesOnly);
    const double largest = std::clamp(solver.eigenvalues().maxCoeff(), 0.0, 1.0);
    return 1.0 - largest;
  }

 private:
  const ModelSet& set_;
  Eigen::MatrixXd query_;  // 42 x k, orthonormal (in the scaled space when weighted)
  Eigen::VectorXd root_;   // sqrt of the weights, empty when unweighted
};

class Msm final : public Metric {
 public:
  explicit Msm(const RetrievalSettings& settings) : alpha_(settings.msm_alpha) {}
  std::string_view name() const override { return "msm"; }
  double alpha() const override { return alpha_; }
  std::unique_ptr<PreparedQuery> prepare(const RetrievalModel& query, const ModelSet& set,
                                         const Eigen::VectorXf* weights) const override {
    return std::make_unique<MsmQuery>(query, set, weights);
  }

 private:
  double alpha_;
};

}  // namespace

std::unique_ptr<Metric> make_msm_metric(const RetrievalSettings& settings) {
  return std::make_unique<Msm>(settings);
}

}  // namespace ps
