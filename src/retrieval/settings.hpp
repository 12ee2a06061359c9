// Settings of the retrieval metrics (paper sections 4.2-4.5 and 5) with the paper's
// defaults, and the stable metric names.
//
// Units. Features are body-centred joint positions in metres, so every subspace
// reconstruction error (eq. 1), DSPM/SM distance (eq. 2, 3) and DTW distance is in
// metres. The paper sets alpha = 0.01 "because typically the range of D_DSPM is
// [0, 10]", i.e. so that alpha * D_max^2 = 1 and p_DSPM spans [1/e, 1], the same span
// as p_Jvh (rank.hpp). Measured here (microbench/retrieval_bench.cpp prints it) between
// the 37 distinct 3 s windows of ten real CMU clips: D_DSPM in [0.23, 1.87] m (median
// 1.11, 95th percentile 1.54; each window's nearest other window: median 0.50 m);
// D_SM in [0.16, 1.87] m; D_DTW in [0.23, 1.88] m; D_MSM in [0.003, 0.72]. So the
// paper's [0, 10] corresponds to about [0, 2] m here, and the same rule gives
// alpha = 0.01 * (10 / 2 m)^2 = 0.25 m^-2 (the default). alpha = 0.01 taken literally
// in metres would leave p_DSPM within 1% of 1 for every behaviour and let the Jvh term
// alone decide the ranking. (Reading the paper's units as CMU ASF length units,
// 0.0564 m, would give 3.1 m^-2 instead, but then its D range would have been [0, 33].)
// MSM's distance (1 - cos^2 of the first canonical angle) is unitless in [0, 1]; by the
// same rule msm_alpha would be 1.
//
// The defaults are not that rule but what `puppetsearch eval` found most accurate with
// the simulated puppeteer on the staged AMC index (docs/benchmarks.md): with alpha =
// 0.25 the Jvh term outweighed the distance and lowered every method's accuracy (DTW
// mean rank 7.1 -> 12.6); alpha = 4 m^-2 (alpha D_max^2 = 16) made Jvh help DTW (6.6 ->
// 6.4 with every limb, 5.0 -> 5.0 with auto limbs) and DSPM (21.6 -> 21.2). MSM gains
// nothing from Jvh at any alpha tried (1 to 256); msm_alpha = 16 keeps the same
// alpha D_max^2 scale as the metres' default.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "core/error.hpp"
#include "retrieval/gplvm.hpp"

namespace ps {

// The paper's alpha = 0.01 for its D range [0, 10], rescaled to the measured range of
// D in metres, [0, 2] (see above), and the default chosen by eval.
constexpr double kPaperDistanceRange = 10.0;
constexpr double kMeasuredDistanceRangeMetres = 2.0;
constexpr double kPaperRuleAlphaPerSquareMetre =
    0.01 * (kPaperDistanceRange / kMeasuredDistanceRangeMetres) * (kPaperDistanceRange / kMeasuredDistanceRangeMetres);
constexpr double kDefaultAlphaPerSquareMetre = 4.0;

struct RetrievalSettings {
  int subspace_dims = 5;      // M' of eq. 1, for SM, MSM and DSPM (paper: 5)
  int samples = 50;           // K of DSPM: frames drawn from each side (paper: 50)
  bool exact = false;         // DSPM uses every frame of both sides instead of K
  std::uint64_t seed = 0x5eed5eedULL;  // for the K-frame draws, so queries reproduce
  double alpha = kDefaultAlphaPerSquareMetre;  // eq. 9 for metre-valued distances, m^-2
  double msm_alpha = 16.0;    // eq. 9 for MSM's unitless distance (chosen by eval)
  // DTW's Sakoe-Chiba band: half-width as a fraction of the longer sequence; 1 or
  // more means no band. 0.05 ranked best in eval (mean rank of DTW+Jvh with auto limbs
  // 5.8 at 0.01, 5.3 at 0.03, 5.2 at 0.05, 6.4 at 0.2, 6.9 at 0.3): the band follows
  // the diagonal of the two lengths, so a slower or faster performance is already
  // aligned, and a wide band lets unrelated motion warp onto the query.
  double dtw_band = 0.05;
  // GP-LVM training (gplvm.hpp): 2-D latent space, 50 training frames per behaviour.
  GplvmSettings gplvm;
  // eq. 9 for the GP-LVM distances, negative log probabilities in nats shifted to be
  // non-negative (gplvm_metrics.cpp). Their range is not [0, 2 m]-like: between
  // distinct behaviours of the small database (microbench/gplvm_bench.cpp) D runs from 148
  // (median 4.9e3) to 1.9e6 nats, and a behaviour's own D is about 70-180. alpha's
  // rule, alpha * D_max^2 = 1, would give 3e-13 and leave Jvh alone to rank; 1e-4
  // (p_metric falls by e at D = 100 nats, a behaviour's distance to itself) lets Jvh
  // reorder only near matches. Not tuned by evaluation.
  double gplvm_alpha = 1e-4;
  // Rank fusion (rank_fusion.cpp): k of 1 / (k + rank); smaller lets the first few
  // ranks of either measure weigh more.
  int fusion_k = 10;
  // The movement measure's (MSM's) weight against the pose measure's in the fusion:
  // below 1, the pose measure orders what both find and the movement measure brings
  // up what the pose measure misses (a reordered performance). 0.25: the evaluation
  // protocol's choice among 1, 0.5 and 0.25 (docs/benchmarks.md).
  double fusion_move_weight = 0.25;

  // Usage error naming the first bad field.
  Status validate() const;
};

// Stable names: "dtw", "sm-pca", "msm", "dspm-pca", "sm-gplvm", "dspm-gplvm",
// "fuse-dtw-msm", "fuse-dspm-msm".
std::span<const std::string_view> metric_names();

}  // namespace ps
