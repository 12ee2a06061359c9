// msm: the mutual subspace method (paper section 5): the squared cosine of the first
// canonical angle between the query's and the behaviour's d-dimensional subspaces is
// the largest eigenvalue of H^T Q Q^T H; the distance is 1 minus it, in [0, 1].
//
// The lower bounds come from Q^T H_b for eight behaviours at a time (the lane bases)
// and, per behaviour, the larger of two bounds on the small matrix: one from its trace
// and Frobenius norm, one from the inverse moments of its complement N = I - M
// (small_eigen.hpp), nearly exact for close matches. The exact eigenvalue is only
// solved (by Laguerre's method) for candidates.
#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "retrieval/metric.hpp"
#include "retrieval/small_eigen.hpp"
#include "retrieval/subspace_error.hpp"
#include "retrieval/subspace_lanes.hpp"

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

// The distance is the smallest eigenvalue of N = I - M (M's eigenvalues are at most 1),
// bounded from N's inverse moments (small_eigen.hpp). The shift and the margin cover
// M's float rounding (entries off by ~1e-6).
constexpr double kShift = 1e-5, kMargin = 2e-5;

// (1 + shift) I - m, row-major into out (m at most kSmallEigenMax square).
template <class Square>
void write_complement(const Square& m, double shift, double* out) {
  const auto n = m.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) out[i * n + j] = (i == j ? 1.0 + shift : 0.0) - static_cast<double>(m(i, j));
  }
}

double smallest_eigenvalue_bound(const SmallMatF& m) {
  const int n = static_cast<int>(m.rows());
  if (n > kSmallEigenMax) return 0.0;
  double complement[kSmallEigenMax * kSmallEigenMax];
  write_complement(m, kShift, complement);
  const auto moments = inverse_moments(complement, n, 0.0);
  if (!moments) return 0.0;
  return std::max(0.0, smallest_eigenvalue_gap_bound(*moments, n) - kShift - kMargin);
}

// Fixed-capacity types for the exact distance of up to kSmall dimensions.
constexpr int kSmall = 8;
using BasisD = Eigen::Matrix<double, kFeatureDims, Eigen::Dynamic, 0, kFeatureDims, kSmall>;
using TinyD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kSmall, kSmall>;

// 1 - largest eigenvalue of the symmetric m (eigenvalues in [0, 1]), as the smallest
// eigenvalue of N = I - m by Laguerre's method (small_eigen.hpp): a few 5 x 5 Cholesky
// factors where an eigensolver costs microseconds. nullopt (use an eigensolver) when N
// is singular or the iteration stalls.
template <class Square>
std::optional<double> smallest_eigenvalue_of_complement(const Square& m) {
  const int n = static_cast<int>(m.rows());
  if (n > kSmallEigenMax) return std::nullopt;
  double complement[kSmallEigenMax * kSmallEigenMax];
  write_complement(m, 0.0, complement);
  const auto smallest = smallest_eigenvalue(complement, n);
  if (!smallest) return std::nullopt;
  return std::clamp(*smallest, 0.0, 1.0);
}

// The exact distance with K known at compile time (K = the query's and the behaviour's
// rank, the usual case): every product is fixed-size and vectorised. The scaled basis
// is made orthonormal in double through its Gram matrix G = U^T U, as H U^-1.
template <int K>
double fixed_distance(const Eigen::MatrixXd& query, const Eigen::Ref<const Eigen::MatrixXf>& basis,
                      const Eigen::VectorXd& root) {
  using Basis = Eigen::Matrix<double, kFeatureDims, K>;
  using Square = Eigen::Matrix<double, K, K>;
  Basis h = basis.cast<double>();
  if (root.size()) h = root.asDiagonal() * h;
  const Basis q = query;
  const Eigen::LLT<Square> llt(h.transpose() * h);
  if (llt.info() != Eigen::Success) return -1.0;  // singular: the caller falls back
  Square c = q.transpose() * h;
  llt.matrixU().template solveInPlace<Eigen::OnTheRight>(c);
  const Square m = c.transpose() * c;
  if (const auto smallest = smallest_eigenvalue_of_complement(m)) return *smallest;
  const Eigen::SelfAdjointEigenSolver<Square> solver(m, Eigen::EigenvaluesOnly);
  return 1.0 - std::clamp(solver.eigenvalues().maxCoeff(), 0.0, 1.0);
}

using FixedDistance = double (*)(const Eigen::MatrixXd&, const Eigen::Ref<const Eigen::MatrixXf>&,
                                 const Eigen::VectorXd&);

FixedDistance fixed_distance_for(int k) {
  return for_lane_dims<FixedDistance>(k, [](auto dims) { return &fixed_distance<decltype(dims)::value>; });
}

using LaneF = Eigen::Array<float, ModelSet::kLanes, 1>;
using LaneD = Eigen::Array<double, ModelSet::kLanes, 1>;

// The bounds of lower_bounds_part for the kLanes behaviours of one lane block at once,
// each SIMD lane a behaviour (ModelSet::lane_bases): C = Q^T W^1/2 H_b, the whitening
// by the scaled basis' Gram matrix (weighted only), M = C^T C and the two bounds above,
// in float except the largest-eigenvalue bound's trace and Frobenius norm (its square
// root would magnify float rounding); the Cholesky is backward stable, so float
// rounding moves the smallest eigenvalue by ~1e-7, far inside the margin. `q` is the
// scaled query, 42 x D row-major with zero columns past its rank; `w` null or the 42
// weights, `margin_scale` their spread. A behaviour's missing columns are zero: M is
// padded with zero rows and columns, which leaves both bounds valid.
template <int D>
void lane_block_bounds(const float* block, const float* q, const float* w, float margin_scale, double* out) {
  LaneF c[D][D];
  // Two basis columns at a time: 2 D accumulators stay in registers (the unrolled
  // loops keep them there) and each broadcast query entry feeds two products.
  for (int j = 0; j < D; j += 2) {
    const bool pair = j + 1 < D;
    LaneF acc0[D], acc1[D];
#pragma GCC unroll 8
    for (int i = 0; i < D; ++i) {
      acc0[i].setZero();
      acc1[i].setZero();
    }
    for (int k = 0; k < kFeatureDims; ++k) {
      const float* row = block + k * D * ModelSet::kLanes;
      const LaneF h0 = Eigen::Map<const LaneF>(row + j * ModelSet::kLanes);
      const LaneF h1 = pair ? LaneF(Eigen::Map<const LaneF>(row + (j + 1) * ModelSet::kLanes)) : LaneF::Zero();
#pragma GCC unroll 8
      for (int i = 0; i < D; ++i) {
        const float qi = q[k * D + i];
        acc0[i] += qi * h0;
        acc1[i] += qi * h1;
      }
    }
#pragma GCC unroll 8
    for (int i = 0; i < D; ++i) {
      c[i][j] = acc0[i];
      if (pair) c[i][j + 1] = acc1[i];
    }
  }
  if (w != nullptr) {
    // G = H_b^T W H_b = L L^T, then C <- C L^-T (the scaled basis made orthonormal).
    LaneF g[D][D];
    for (int a = 0; a < D; ++a) {
      for (int b = a; b < D; ++b) g[a][b].setZero();
    }
    for (int k = 0; k < kFeatureDims; ++k) {
      LaneF h[D];
#pragma GCC unroll 8
      for (int j = 0; j < D; ++j) h[j] = Eigen::Map<const LaneF>(block + (k * D + j) * ModelSet::kLanes);
      for (int a = 0; a < D; ++a) {
        const LaneF wh = w[k] * h[a];
        for (int b = a; b < D; ++b) g[a][b] += wh * h[b];
      }
    }
    LaneF l[D][D], inverse_diag[D];  // divisions are slow: one per column
    for (int j = 0; j < D; ++j) {
      LaneF diag = g[j][j];
      for (int m = 0; m < j; ++m) diag -= l[j][m] * l[j][m];
      // A missing (zero) column: its entries stay zero. (max, not select: Eigen's select
      // is not vectorised, and this runs for every block.)
      diag = diag.max(1e-12f);
      inverse_diag[j] = diag.sqrt().inverse();
      for (int i = j + 1; i < D; ++i) {
        LaneF v = g[j][i];
        for (int m = 0; m < j; ++m) v -= l[i][m] * l[j][m];
        l[i][j] = v * inverse_diag[j];
      }
    }
    for (int i = 0; i < D; ++i) {
      for (int j = 0; j < D; ++j) {
        LaneF v = c[i][j];
        for (int m = 0; m < j; ++m) v -= c[i][m] * l[j][m];
        c[i][j] = v * inverse_diag[j];
      }
    }
  }
  LaneF m[D][D];
  LaneD trace = LaneD::Zero(), frob2 = LaneD::Zero();
  for (int a = 0; a < D; ++a) {
    for (int b = a; b < D; ++b) {
      LaneF v = LaneF::Zero();
#pragma GCC unroll 8
      for (int i = 0; i < D; ++i) v += c[i][a] * c[i][b];
      m[a][b] = v;
      m[b][a] = v;
      const LaneD vd = v.template cast<double>();
      frob2 += (a == b ? 1.0 : 2.0) * vd * vd;
      if (a == b) trace += vd;
    }
  }
  // Largest eigenvalue bound (largest_eigenvalue_bound, n = D) and the distance from it.
  const LaneD t = trace / D;
  const LaneD spread = ((D - 1) * (frob2 / D - t * t)).max(0.0).sqrt();
  const LaneD largest = (t + spread).min(trace);
  LaneD lower = (1.0 - (largest + 1e-4 * static_cast<double>(margin_scale)).min(1.0)).max(0.0);
  // Smallest eigenvalue of N = (1 + shift) I - M (smallest_eigenvalue_bound), by lanes;
  // a lane whose N is not positive definite keeps the bound above.
  LaneF least_pivot = LaneF::Ones();  // positive where N is positive definite
  LaneF n[D][D], inverse_pivot[D];
  for (int j = 0; j < D; ++j) {
    LaneF diag = (1.0f + static_cast<float>(kShift)) - m[j][j];
    for (int k = 0; k < j; ++k) diag -= n[j][k] * n[j][k];
    least_pivot = least_pivot.min(diag);
    inverse_pivot[j] = diag.max(1e-30f).sqrt().inverse();  // a lane left invalid may overflow: unused
    for (int i = j + 1; i < D; ++i) {
      LaneF v = -m[i][j];
      for (int k = 0; k < j; ++k) v -= n[i][k] * n[j][k];
      n[i][j] = v * inverse_pivot[j];
    }
  }
  // X = L^-1 by columns, then N^-1 = X^T X in double: its trace s1 and squared norm s2
  // give the bound of small_eigen.hpp (in float, n s2 - s1^2 would cancel).
  LaneF x[D][D];
  for (int col = 0; col < D; ++col) {
    for (int i = col; i < D; ++i) {
      LaneF v = LaneF::Constant(i == col ? 1.0f : 0.0f);
      for (int k = col; k < i; ++k) v -= n[i][k] * x[k][col];
      x[i][col] = v * inverse_pivot[i];
    }
  }
  LaneD xd[D][D];
  for (int col = 0; col < D; ++col) {
    for (int i = col; i < D; ++i) xd[i][col] = x[i][col].template cast<double>();
  }
  LaneD s1 = LaneD::Zero(), s2 = LaneD::Zero();
  for (int p = 0; p < D; ++p) {
    for (int r = p; r < D; ++r) {
      LaneD v = LaneD::Zero();
      for (int i = r; i < D; ++i) v += xd[i][p] * xd[i][r];
      if (p == r) {
        s1 += v;
        s2 += v * v;
      } else {
        s2 += 2.0 * v * v;
      }
    }
  }
  // As smallest_eigenvalue_gap_bound; the float factor's own rounding is in the margin.
  const LaneD inverse_spread = ((D - 1) * (D * s2 - s1 * s1).max(0.0)).sqrt();
  const LaneD smallest = (D / (s1 + inverse_spread) - kShift - kMargin * static_cast<double>(margin_scale)).max(0.0);
  lower = (least_pivot > 0.0f).template cast<double>().select(lower.max(smallest), lower);
  for (int lane = 0; lane < ModelSet::kLanes; ++lane) out[lane] = lower(lane);
}

using LaneBlockBounds = void (*)(const float*, const float*, const float*, float, double*);

LaneBlockBounds lane_block_bounds_for(int d) {
  return for_lane_dims<LaneBlockBounds>(d, [](auto dims) { return &lane_block_bounds<decltype(dims)::value>; });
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
    if (q.cols() <= kSmall) query_small_ = q;
    fixed_distance_ = fixed_distance_for(static_cast<int>(q.cols()));
    const int d = set.subspace_dims();
    if (set.has_lane_bases() && k <= d) lane_kernel_ = lane_block_bounds_for(d);
    if (lane_kernel_ != nullptr) {
      // Q^T W^1/2 as the lane kernel reads it: 42 x d row-major, zero columns past k.
      lane_query_.assign(static_cast<std::size_t>(kFeatureDims) * d, 0.0f);
      for (int r = 0; r < kFeatureDims; ++r) {
        const float scale = root_.size() ? static_cast<float>(root_(r)) : 1.0f;
        for (int i = 0; i < k; ++i) lane_query_[static_cast<std::size_t>(r * d + i)] = static_cast<float>(q(r, i)) * scale;
      }
      if (weights != nullptr) {
        lane_weights_ = *weights;
        lane_margin_scale_ = weights->maxCoeff() / weights->minCoeff();
      }
    }
  }

  void lower_bounds(std::span<double> out) const override { lower_bounds_part(out, 0, set_.size()); }

  bool lower_bounds_part(std::span<double> out, int begin, int end) const override {
    if (lane_kernel_ != nullptr) {
      constexpr int kLanes = ModelSet::kLanes;
      const float* w = lane_weights_.size() ? lane_weights_.data() : nullptr;
      double lanes[kLanes];
      for (int g = begin / kLanes; g * kLanes < end; ++g) {
        lane_kernel_(set_.lane_bases(g), lane_query_.data(), w, lane_margin_scale_, lanes);
        for (int l = 0; l < kLanes; ++l) {
          const int b = g * kLanes + l;
          if (b >= begin && b < end) out[static_cast<std::size_t>(b)] = lanes[l];
        }
      }
      return true;
    }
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
    if (kb == query_.cols() && fixed_distance_ != nullptr) {
      // Negative: the basis' Gram matrix is singular; the general paths below cope.
      const double distance = fixed_distance_(query_, set_.bases().middleCols(static_cast<Eigen::Index>(b) * d, kb), root_);
      if (distance >= 0) return distance;
    }
    if (kb <= kSmall && query_.cols() <= kSmall) {
      // The usual case without a heap allocation: the scaled basis made orthonormal in
      // double through its Gram matrix G = U^T U, H U^-1.
      BasisD h = set_.bases().middleCols(static_cast<Eigen::Index>(b) * d, kb).cast<double>();
      if (root_.size()) h = root_.asDiagonal() * h;
      const Eigen::LLT<TinyD> llt(h.transpose().lazyProduct(h));
      if (llt.info() == Eigen::Success) {
        TinyD c = query_small_.transpose().lazyProduct(h);
        llt.matrixU().solveInPlace<Eigen::OnTheRight>(c);
        const TinyD m = c.transpose().lazyProduct(c);
        if (const auto smallest = smallest_eigenvalue_of_complement(m)) return *smallest;
        const Eigen::SelfAdjointEigenSolver<TinyD> solver(m, Eigen::EigenvaluesOnly);
        return 1.0 - std::clamp(solver.eigenvalues().maxCoeff(), 0.0, 1.0);
      }
    }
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
  BasisD query_small_;     // the same when k <= kSmall
  FixedDistance fixed_distance_ = nullptr;  // for behaviours of the query's rank
  Eigen::VectorXd root_;   // sqrt of the weights, empty when unweighted
  LaneBlockBounds lane_kernel_ = nullptr;  // null: the general path below
  std::vector<float> lane_query_;
  Eigen::VectorXf lane_weights_;
  float lane_margin_scale_ = 1;  // the weights' spread: the float whitening's error grows with it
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
