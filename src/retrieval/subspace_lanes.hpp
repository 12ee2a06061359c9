// The lane (eight behaviours per SIMD register) form of forward_lower_bounds, used by
// it when the set has lane bases; internal to retrieval.
#pragma once

#include <span>
#include <vector>

#include "retrieval/model.hpp"

namespace ps {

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

}  // namespace ps
