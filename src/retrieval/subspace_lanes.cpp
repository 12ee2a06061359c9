// forward_lower_bounds (subspace_error.hpp) over ModelSet::lane_bases: each SIMD lane
// a behaviour, so the products need no packing and the per-behaviour arithmetic
// (the small Gram solve, the rounding margin, the maximum over the probe rows) runs
// eight behaviours at once. Same bound, same margin as the plain path.
#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "retrieval/subspace_lanes.hpp"

namespace ps {

namespace {

constexpr int kLanes = ModelSet::kLanes;
using LaneF = Eigen::Array<float, kLanes, 1>;
using LaneD = Eigen::Array<double, kLanes, 1>;

template <int D>
void forward_block(const ForwardProbe& p, const ModelSet& set, int g, double* out /* the block's */) {
  const float* block = set.lane_bases(g);
  const bool weighted = p.weighted;
  // The block's means, gathered once: mean[k] holds entry k of each behaviour's.
  LaneF mean[kFeatureDims];
  const int first = g * kLanes;
  const int count = std::min(kLanes, set.size() - first);
  for (int k = 0; k < kFeatureDims; ++k) {
    mean[k].setZero();
    for (int l = 0; l < count; ++l) mean[k](l) = set.means()(k, first + l);
  }
  // delta = probe mean - behaviour mean; a = H^T W delta, dd = delta^T W delta.
  LaneF a[D], dd = LaneF::Zero(), mean2 = LaneF::Zero();
#pragma GCC unroll 8
  for (int j = 0; j < D; ++j) a[j].setZero();
  for (int k = 0; k < kFeatureDims; ++k) {
    const LaneF delta = p.mean[k] - mean[k];
    const LaneF wdelta = p.w[k] * delta;
    dd += delta * wdelta;
    mean2 += mean[k] * mean[k];
    const float* row = block + k * D * kLanes;
#pragma GCC unroll 8
    for (int j = 0; j < D; ++j) a[j] += Eigen::Map<const LaneF>(row + j * kLanes) * wdelta;
  }
  const LaneF mnorm = mean2.sqrt() + p.mean_norm;
  // Weighted: quad = u^T G^-1 u with G = H^T W H = L L^T, as |L^-1 u|^2.
  LaneF l[D][D], inverse_diag[D];
  if (weighted) {
    LaneD gram[D][D];
    for (int i = 0; i < D; ++i) {
      for (int j = i; j < D; ++j) gram[i][j].setZero();
    }
    for (int k = 0; k < kFeatureDims; ++k) {
      LaneD h[D];
      for (int j = 0; j < D; ++j) h[j] = Eigen::Map<const LaneF>(block + (k * D + j) * kLanes).template cast<double>();
      for (int i = 0; i < D; ++i) {
        const LaneD wh = static_cast<double>(p.w[k]) * h[i];
        for (int j = i; j < D; ++j) gram[i][j] += wh * h[j];
      }
    }
    LaneD ld[D][D], inv[D];
    for (int j = 0; j < D; ++j) {
      LaneD diag = gram[j][j];
      for (int m = 0; m < j; ++m) diag -= ld[j][m] * ld[j][m];
      diag = diag.max(1e-12);  // a missing (zero) column: its entries stay zero (select is not vectorised)
      inv[j] = diag.sqrt().inverse();
      for (int i = j + 1; i < D; ++i) {
        LaneD v = gram[j][i];
        for (int m = 0; m < j; ++m) v -= ld[i][m] * ld[j][m];
        ld[i][j] = v * inv[j];
      }
      inverse_diag[j] = inv[j].template cast<float>();
      for (int i = j + 1; i < D; ++i) l[i][j] = ld[i][j].template cast<float>();
    }
  }
  LaneF best = LaneF::Zero();
  for (int r = 0; r < p.rows; ++r) {
    const float* x = p.r.data() + static_cast<std::size_t>(r) * kFeatureDims;  // W x~, row r
    LaneF u[D], dot = LaneF::Zero();
#pragma GCC unroll 8
    for (int j = 0; j < D; ++j) u[j] = a[j];
    for (int k = 0; k < kFeatureDims; ++k) {
      const float xk = x[k];
      const float* row = block + k * D * kLanes;
      dot += xk * mean[k];
#pragma GCC unroll 8
      for (int j = 0; j < D; ++j) u[j] += xk * Eigen::Map<const LaneF>(row + j * kLanes);
    }
    LaneF quad = LaneF::Zero();
    if (weighted) {
      LaneF y[D];
      for (int j = 0; j < D; ++j) {
        LaneF v = u[j];
        for (int m = 0; m < j; ++m) v -= l[j][m] * y[m];
        y[j] = v * inverse_diag[j];
        quad += y[j] * y[j];
      }
    } else {
#pragma GCC unroll 8
      for (int j = 0; j < D; ++j) quad += u[j] * u[j];
    }
    const float self = p.self[static_cast<std::size_t>(r)];
    const LaneF n2 = self + 2.0f * (p.rpm[static_cast<std::size_t>(r)] - dot) + dd;
    const LaneF tol = p.tolerance_scale * 1e-5f * (self + 2.0f * p.rnorm[static_cast<std::size_t>(r)] * mnorm + dd + quad);
    best = best.max(n2 - quad - tol);
  }
  for (int lane = 0; lane < count; ++lane) out[lane] = std::sqrt(static_cast<double>(best(lane)));
}

using ForwardBlock = void (*)(const ForwardProbe&, const ModelSet&, int, double*);

ForwardBlock forward_block_for(int d) {
  return for_lane_dims<ForwardBlock>(d, [](auto dims) { return &forward_block<decltype(dims)::value>; });
}

// The backward bound for one lane block: the same algebra as forward_block with the
// roles swapped (the rows vary by lane, the subspace is the query's, shared).
template <int D>
void backward_block(const BackwardQuery& q, const ModelSet& set, int g, double* out /* the block's */) {
  const float* probes = set.lane_probes(g);
  LaneF best = LaneF::Zero();
  for (int p = 0; p < ModelSet::kBackwardProbes; ++p) {
    const float* y = probes + p * kFeatureDims * kLanes;
    LaneF u[D], self = LaneF::Zero();
#pragma GCC unroll 8
    for (int j = 0; j < D; ++j) u[j].setZero();
    for (int k = 0; k < kFeatureDims; ++k) {
      const LaneF z = Eigen::Map<const LaneF>(y + k * kLanes) - q.mean[k];
      self += q.w[k] * z * z;
#pragma GCC unroll 8
      for (int j = 0; j < D; ++j) u[j] += q.wbasis[k * D + j] * z;  // H^T W z
    }
    LaneF quad = LaneF::Zero();
    if (q.weighted) {
      for (int i = 0; i < D; ++i) {
        LaneF row = LaneF::Zero();
        for (int j = 0; j < D; ++j) row += q.gram_inverse[i * D + j] * u[j];
        quad += u[i] * row;
      }
    } else {
#pragma GCC unroll 8
      for (int j = 0; j < D; ++j) quad += u[j] * u[j];
    }
    // Rounding margin as forward_block's: 42-term float sums, the float basis'
    // departure from orthonormality, and the weights' spread.
    const LaneF tol = q.tolerance_scale * 1e-5f * (self + quad);
    best = best.max(self - quad - tol);
  }
  for (int lane = 0; lane < std::min(kLanes, set.size() - g * kLanes); ++lane) {
    out[lane] = std::max(out[lane], std::sqrt(static_cast<double>(best(lane))));
  }
}

using BackwardBlock = void (*)(const BackwardQuery&, const ModelSet&, int, double*);

BackwardBlock backward_block_for(int d) {
  return for_lane_dims<BackwardBlock>(d, [](auto dims) { return &backward_block<decltype(dims)::value>; });
}

}  // namespace

bool forward_lower_bounds_lanes(const ForwardProbe& probe, const ModelSet& set, std::span<double> out,
                                int begin, int end) {
  const ForwardBlock kernel = set.has_lane_bases() ? forward_block_for(set.subspace_dims()) : nullptr;
  if (kernel == nullptr) return false;
  double scratch[kLanes];
  for (int g = begin / kLanes; g * kLanes < end; ++g) {
    const int first = g * kLanes;
    if (first >= begin && first + kLanes <= end) {
      kernel(probe, set, g, out.data() + first);
      continue;
    }
    kernel(probe, set, g, scratch);  // a block straddling begin or end
    for (int b = std::max(first, begin); b < std::min({first + kLanes, end, set.size()}); ++b) {
      out[static_cast<std::size_t>(b)] = scratch[b - first];
    }
  }
  return true;
}

BackwardQuery prepare_backward(const Eigen::Ref<const Eigen::MatrixXf>& basis, const Eigen::Ref<const Eigen::VectorXf>& mean,
                               const Eigen::VectorXf* weights) {
  BackwardQuery q;
  const int d = static_cast<int>(basis.cols());
  q.dims = d;
  if (d > ModelSet::kMaxLaneDims) return q;
  const Eigen::VectorXf w = weights ? *weights : Eigen::VectorXf::Ones(kFeatureDims);
  for (int k = 0; k < kFeatureDims; ++k) {
    q.mean[k] = mean(k);
    q.w[k] = w(k);
    for (int j = 0; j < d; ++j) q.wbasis[k * d + j] = w(k) * basis(k, j);
  }
  if (weights != nullptr) {
    q.weighted = true;
    q.tolerance_scale = w.maxCoeff() / w.minCoeff();
    const Eigen::MatrixXd h = basis.cast<double>();
    Eigen::MatrixXd gram = h.transpose() * w.cast<double>().asDiagonal() * h;
    for (int j = 0; j < d; ++j) {
      if (gram(j, j) <= 1e-12) gram(j, j) = 1.0;  // a zero (padding) column
    }
    const Eigen::MatrixXd inverse = gram.ldlt().solve(Eigen::MatrixXd::Identity(d, d));
    for (int i = 0; i < d; ++i) {
      for (int j = 0; j < d; ++j) q.gram_inverse[i * d + j] = static_cast<float>(inverse(i, j));
    }
  }
  return q;
}

bool raise_by_backward_bounds(const BackwardQuery& query, const ModelSet& set, std::span<double> out, int begin,
                              int end) {
  if (!set.has_lane_bases() || query.dims != set.subspace_dims()) return false;
  const BackwardBlock kernel = backward_block_for(query.dims);
  if (kernel == nullptr) return false;
  double scratch[kLanes];
  for (int g = begin / kLanes; g * kLanes < end; ++g) {
    const int first = g * kLanes;
    const int stop = std::min({first + kLanes, end, set.size()});
    for (int b = first; b < first + kLanes; ++b) scratch[b - first] = b >= begin && b < stop ? out[static_cast<std::size_t>(b)] : 0.0;
    kernel(query, set, g, scratch);
    for (int b = std::max(first, begin); b < stop; ++b) out[static_cast<std::size_t>(b)] = scratch[b - first];
  }
  return true;
}

}  // namespace ps
