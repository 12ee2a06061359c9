#include "retrieval/settings.hpp"

#include <array>
#include <cmath>

#include "features/feature_joints.hpp"

namespace ps {

Status RetrievalSettings::validate() const {
  if (subspace_dims < 1 || subspace_dims > kFeatureDims) {
    return make_error(ErrorKind::usage, "subspace dimensions must be in [1, {}], got {}",
                      kFeatureDims, subspace_dims);
  }
  if (samples < 1 || samples > 100000) {
    return make_error(ErrorKind::usage, "DSPM sample count K must be in [1, 100000], got {}",
                      samples);
  }
  if (!std::isfinite(alpha) || alpha <= 0) {
    return make_error(ErrorKind::usage, "alpha must be positive and finite, got {}", alpha);
  }
  if (!std::isfinite(msm_alpha) || msm_alpha <= 0) {
    return make_error(ErrorKind::usage, "MSM alpha must be positive and finite, got {}",
                      msm_alpha);
  }
  if (!std::isfinite(dtw_band) || dtw_band <= 0) {
    return make_error(ErrorKind::usage, "DTW band must be a positive fraction, got {}",
                      dtw_band);
  }
  if (!std::isfinite(gplvm_alpha) || gplvm_alpha <= 0) {
    return make_error(ErrorKind::usage, "GP-LVM alpha must be positive and finite, got {}",
                      gplvm_alpha);
  }
  if (fusion_k < 1 || fusion_k > 10000) {
    return make_error(ErrorKind::usage, "fusion k must be in [1, 10000], got {}", fusion_k);
  }
  if (!std::isfinite(fusion_move_weight) || fusion_move_weight <= 0 || fusion_move_weight > 100) {
    return make_error(ErrorKind::usage, "fusion weight must be in (0, 100], got {}", fusion_move_weight);
  }
  return gplvm.validate();
}

std::span<const std::string_view> metric_names() {
  static constexpr std::array<std::string_view, 8> kNames = {
      "dtw", "sm-pca", "msm", "dspm-pca", "sm-gplvm", "dspm-gplvm", "fuse-dtw-msm", "fuse-dspm-msm"};
  return kNames;
}

}  // namespace ps
