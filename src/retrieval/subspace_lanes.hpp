// The lane (eight behaviours per SIMD register) form of forward_lower_bounds, used by
// it when the set has lane bases; internal to retrieval.
#pragma once

#include <span>
#include <type_traits>
#include <vector>

#include "retrieval/model.hpp"

namespace ps {

// The kernel compiled for d (1 to ModelSet::kMaxLaneDims), null for another d:
// make(std::integral_constant<int, D>{}) returns the kernel for D. Sanitizer builds
// (PUPPETSEARCH_LANES_DEFAULT_DIMS_ONLY) compile the paper's d = 5 alone and take the
// general path for other d: each size of these unrolled kernels costs minutes of
// compilation under ASan.
template <class Kernel, class Make>
Kernel for_lane_dims(int d, const Make& make) {
#ifdef PUPPETSEARCH_LANES_DEFAULT_DIMS_ONLY
  return d == 5 ? make(std::integral_constant<int, 5>{}) : nullptr;
#endif
  switch (d) {
    case 1: return make(std::integral_constant<int, 1>{});
    case 2: return make(std::integral_constant<int, 2>{});
    case 3: return make(std::integral_constant<int, 3>{});
    case 4: return make(std::integral_constant<int, 4>{});
    case 5: return make(std::integral_constant<int, 5>{});
    case 6: return make(std::integral_constant<int, 6>{});
    case 7: return make(std::integral_constant<int, 7>{});
    case 8: return make(std::integral_constant<int, 8>{});
    default: return nullptr;
  }
}
static_assert(ModelSet::kMaxLaneDims == 8, "for_lane_dims covers 1 to 8");

// The probe rows as forward_lower_bounds prepares them (subspace_error.cpp).
struct ForwardProbe {
  int rows = 0;
  std::vector<float> r;                  // rows x 42, row-major: W (x - probe mean)
  std::vector<float> self, rpm, rnorm;   // per row: |x~|_w^2, (W x~) . mean, |W x~|
  float mean[kFeatureDims] = {};         // the probe rows' mean
  float mean_norm = 0;
  float w[kFeatureDims] = {};            // the weights (ones when unweighted)
  bool weighted = false;
  float tolerance_scale = 1;             // the weights' spread, max / min
};

// Bounds for behaviours [begin, end) into out; false (nothing done) without lane bases
// or for more than ModelSet::kMaxLaneDims dimensions.
bool forward_lower_bounds_lanes(const ForwardProbe& probe, const ModelSet& set, std::span<double> out,
                                int begin, int end);

// DSPM's backward direction: the query's subspace, prepared once per query.
struct BackwardQuery {
  int dims = 0;                             // d, at most ModelSet::kMaxLaneDims
  float wbasis[kFeatureDims * 8] = {};      // W H_q, 42 x d row-major (zero columns past its rank)
  float mean[kFeatureDims] = {};            // the query's mean
  float w[kFeatureDims] = {};               // the weights (ones when unweighted)
  float gram_inverse[8 * 8] = {};           // (H_q^T W H_q)^-1, d x d row-major, weighted only
  bool weighted = false;
  float tolerance_scale = 1;                // the weights' spread, max / min
};
BackwardQuery prepare_backward(const Eigen::Ref<const Eigen::MatrixXf>& basis, const Eigen::Ref<const Eigen::VectorXf>& mean,
                               const Eigen::VectorXf* weights);

// For behaviours [begin, end): out[b] = max(out[b], a lower bound on the largest error
// of b's frames in the query's subspace, from ModelSet::lane_probes). False (nothing
// done) without them.
bool raise_by_backward_bounds(const BackwardQuery& query, const ModelSet& set, std::span<double> out, int begin,
                              int end);

}  // namespace ps
