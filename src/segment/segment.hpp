// Cutting long clips into distinct behaviours (paper section 4.1, "Behaviors in a
// database"), with the probabilistic-PCA method of Barbič, Safonova, Pan, Faloutsos,
// Hodgins and Pollard, "Segmenting motion capture data into distinct behaviors",
// Graphics Interface 2004, section 3.2 (cited below as [BSP04]).
//
// The method, online from the start of the clip to its end:
//   1. Fit a Gaussian to the first K frames of the current segment with probabilistic
//      PCA: the r leading principal directions keep their own variances, r being the
//      fewest that keep `variance_kept` of the total; the other D - r directions share
//      one isotropic noise variance sigma^2, the mean of the discarded eigenvalues.
//   2. H = the mean squared Mahalanobis distance of the next T frames under it.
//   3. K += step, repeat. While the segment stays one behaviour H stays flat or falls
//      (the model sees more of it); when the next T frames leave the behaviour, H rises
//      and falls again once the model has absorbed them. A cut goes at the peak: once
//      H has risen above `peak_ratio` (rho) times the lowest H of the segment so far
//      (or, with rho = 0, [BSP04]'s rule: after some dH = H(K) - H(K - step) above
//      `peak_threshold` R), at the first K where dH turns negative, at frame K - step;
//      the search restarts there with K = K0.
//   A cut needs K0 frames before it and T after it, so every behaviour is at least
//   min(K0, T) frames long and a clip shorter than K0 + T + 2 steps stays whole.
//
// Settings and where they come from. [BSP04] worked on CMU data at 120 fps; its text
// could not be retrieved for this implementation, so its values below are as we recall
// them, and R was re-tuned on the 111 staged CMU AMC clips (699 s):
//   model_window_s  K0 = 150 frames at 120 fps [BSP04]: about a second, long enough
//                   to hold a cycle of most behaviours.
//   test_window_s   T = 150 frames [BSP04].
//   step_s          Delta = 10 frames [BSP04].
//   variance_kept   tau for choosing r; [BSP04] picks r as in its PCA method, by the
//                   share of variance kept; 0.90 as there. On body features this
//                   keeps r = 1..4 dimensions.
//   peak_threshold  R. [BSP04] used 15 on 56-D quaternions. H is a sum over the D
//                   dimensions and its scale depends on the representation: on body
//                   features H runs from ~30 to several thousand, and R = 15 cuts at
//                   noise (305 behaviours on the staged clips, one per 2.3 s). R = 50
//                   gives 256 behaviours (one per 2.7 s; the puppet paper's database
//                   had one per 3.5 s): cuts leave 1.3 to 21 s (7 over 10 s), 59
//                   clips stay whole (the shortest 1.06 s). R is on a plateau there
//                   (R = 45: 266, 55: 256, 60: 253, 100: 217).
//   peak_ratio      rho, ours. R asks each step for a rise of fixed size, but H's
//                   level moves by two orders of magnitude between behaviours and a
//                   change that the test window takes in over T frames rises by a
//                   step's share of its whole rise: R missed changes such as jog to
//                   arm raises in 13_31 (H from 35 to 300 over 1.5 s, 15 a step) and
//                   cut within a behaviour whose H runs high. A rise relative to the
//                   segment's own lowest H is free of H's scale. rho = 3 against the
//                   changes of activity labelled by hand in five exercise trials
//                   (tests/segment/data/activity_changes.tsv): recall 0.89 at
//                   precision 0.73 within 1 s, where R = 50 gives 0.78 at 0.58
//                   (rho = 2.75: 0.85 at 0.66, 3.5: 0.85 at 0.72, 4: 0.81 at 0.71).
//                   The 111 staged AMC clips give 177 behaviours (one per 4.0 s; R:
//                   256, one per 2.7 s), 84 clips left whole.
//   min_variance    ours: a floor on every variance of the model, so still poses (all
//                   eigenvalues near zero) give finite distances; in squared units of the
//                   representation (m^2 for body features: 1e-6 is 1 mm).
//
// Representation. [BSP04] fed joint-angle quaternions. The default here is the
// paper's 42-D body-centred joint positions (features/body_features.hpp): it is
// heading-invariant, is what the database stores anyway, and is ~7x faster than the
// quaternions (D = 42 instead of 104 on CMU skeletons; the eigen-decomposition is
// O(D^3)): 0.43 s against 2.9 s for the 699 s of staged clips in Release on one core
// (microbench/segment_bench.cpp). Both give similar densities (R = 15: 305 vs 335
// behaviours; R = 50: 256 vs 298). Quaternions of every rotating non-root joint
// (hemisphere kept continuous over time) are SegmentRepresentation::joint_quaternions.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"
#include "features/body_features.hpp"
#include "skeleton/clip.hpp"

namespace ps {

enum class SegmentRepresentation {
  body_features,      // 42-D body-centred joint positions, metres
  joint_quaternions,  // 4 numbers per rotating non-root joint
};

struct SegmentSettings {
  SegmentRepresentation representation = SegmentRepresentation::body_features;
  double model_window_s = 1.25;  // K0: 150 frames at 120 fps
  double test_window_s = 1.25;   // T: 150 frames at 120 fps
  double step_s = 1.0 / 12.0;    // Delta: 10 frames at 120 fps
  double variance_kept = 0.90;   // tau, in (0, 1]
  double peak_ratio = 3.0;       // rho; 0: cut by R instead
  double peak_threshold = 50.0;  // R, in units of H (only when peak_ratio is 0)
  double min_variance = 1e-6;    // floor on the model's variances

  // Rejects non-finite or out-of-range values (windows 1 ms to 60 s, step no longer
  // than either window).
  Status validate() const;
};

// The same settings in frames, for segment_features().
struct PpcaWindows {
  int model_frames = 150;  // K0, at least 2
  int test_frames = 150;   // T, at least 1
  int step_frames = 10;    // Delta, at least 1
  double variance_kept = 0.90;
  double peak_ratio = 3.0;
  double peak_threshold = 50.0;
  double min_variance = 1e-6;

  static PpcaWindows from(const SegmentSettings& settings, double fps);
  Status validate() const;
};

// Source frames [start_frame, end_frame).
struct Segment {
  int start_frame = 0;
  int end_frame = 0;
  int frames() const { return end_frame - start_frame; }
  friend bool operator==(const Segment&, const Segment&) = default;
};

// One evaluation of H, for plots and tests.
struct PpcaSample {
  int segment_start = 0;  // frame where the current segment began
  int model_frames = 0;   // K
  int kept_dims = 0;      // r
  double noise_variance = 0.0;  // sigma^2
  double h = 0.0;         // mean squared Mahalanobis distance of the next T frames
};

// Frames x dims matrix, one frame per row.
using SegmentInput = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Segments of a frames x dims matrix; they tile [0, frames) in order. An empty matrix
// gives no segments. Non-finite values are an error. Deterministic. `trace`, if given,
// receives every H evaluated.
Expected<std::vector<Segment>> segment_features(const Eigen::Ref<const SegmentInput>& data,
                                                const PpcaWindows& windows,
                                                std::vector<PpcaSample>* trace = nullptr);

// The matrix a clip is segmented on under this representation; body features find
// their joints with `mapping` (null: by name), as the import does.
Expected<SegmentInput> segment_input(const Clip& clip, SegmentRepresentation representation,
                                     const JointMapping* mapping = nullptr);

// Behaviours of a clip: segments tiling [0, clip.frames), windows converted with the
// clip's frame rate.
Expected<std::vector<Segment>> segment_clip(const Clip& clip, const SegmentSettings& settings = {},
                                            const JointMapping* mapping = nullptr);

}  // namespace ps
