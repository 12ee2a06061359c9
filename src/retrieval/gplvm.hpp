// Gaussian process latent variable models (Lawrence 2004; paper section 4.4): one per
// behaviour, trained at import on a subsample of its frames, and one per DSPM query,
// trained at query time on its K sampled frames.
//
// Model. Y (N x 42) are the training frames minus their mean; each column of Y is
// drawn from N(0, K) (eq. 4) with the kernel
//   k(l, l') = a exp(-gamma/2 |l - l'|^2) + b + w [l and l' are the same point]
// (RBF, bias and white noise). Training minimises, over the latent points L (N x q,
// initialised by PCA and scaled to unit variance) and log a, log gamma, log b,
// log(w - w_min), the negative log likelihood of eq. 4 plus Lawrence's unit Gaussian
// prior on the latent points,
//   E = D/2 log|K| + 1/2 tr(K^-1 Y Y^T) + N D/2 log 2 pi + 1/2 |L|^2,
// with L-BFGS (LBFGSpp) on analytic gradients:
//   G = dE/dK = 1/2 (D K^-1 - K^-1 Y Y^T K^-1), P = G o K_rbf,
//   dE/dL = -2 gamma (diag(P 1) L - P L) + L,  dE/dlog a = sum P,
//   dE/dlog gamma = -gamma/2 sum P o R2,  dE/dlog b = b sum G,  dE/dlog(w - w_min) = (w - w_min) tr G.
//
// Serving (eq. 5, 6): at a learned latent point l_i the predictive mean is
// m_i = mean + Y^T K^-1 k(l_i) and the variance sigma_i^2 = k(l_i, l_i) - k(l_i)^T K^-1 k(l_i),
// with k(l_i) the noise-free kernel column; so M = Y - w K^-1 Y + mean and
// sigma_i^2 = (a + b + w) - k(l_i)^T K^-1 k(l_i) = w (2 - w [K^-1]_ii), in [w, 2w] (k(l_i, l_i)
// includes the new observation's white noise). With that, -log P(x | l_i) = D/2 log(2 pi sigma_i^2) + |x - m_i|^2 / (2 sigma_i^2).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"
#include "features/body_features.hpp"

namespace ps {

// Training settings (RetrievalSettings carries them; defaults are the paper's 2-D
// latent space and the K = 50 frames DSPM samples).
struct GplvmSettings {
  int latent_dims = 2;     // q (paper: 2; it also tried 5)
  int frames = 50;         // training frames per behaviour, evenly spaced in time
  int iterations = 200;    // L-BFGS iteration cap
  double min_noise_variance = 1e-6;  // m^2: (1 mm)^2 keeps K well conditioned
  // The white noise is kept above motion_floor times motion_noise_floor() (below), the
  // offset of a frame from its nearest training frame, so that the model tolerates the
  // frames it was not trained on. Without it w collapses to ~1e-6 m^2 on 50 of 90
  // frames and an untrained frame of the behaviour itself costs thousands of nats.
  double motion_floor = 1.0;

  Status validate() const;
};

// What a trained model is, as stored in the index: the training frames (indices into
// the behaviour's feature rows), the latent points and the kernel.
struct GplvmParams {
  std::vector<int> frames;  // N ascending indices of the training frames
  Eigen::MatrixXd latent;   // N x q
  double rbf_variance = 1;  // a, m^2
  double inverse_width = 1; // gamma, per squared latent unit
  double bias_variance = 0; // b, m^2
  double noise_variance = 0;  // w, m^2
  double log_likelihood = 0;  // of eq. 4 (without the latent prior) at the optimum
  int latent_dims() const { return static_cast<int>(latent.cols()); }
};

struct GplvmTrainReport {
  double initial_objective = 0;  // E at the PCA initialisation
  double final_objective = 0;    // E at the returned parameters
  int iterations = 0;
  std::vector<double> history;   // E after each accepted L-BFGS evaluation that improved it
};

// Per-coordinate variance of a frame's offset from its nearest training frame, m^2:
// with training frames g = rows / N apart, a frame lies at most g/2 frames from one,
// so 1/4 of the mean over t of |x(t+g) - x(t)|^2 / 42, with g capped at 2 frames.
double motion_noise_floor(const Eigen::Ref<const FeatureMatrix>& features, const std::vector<int>& frames);

// N evenly spaced frame indices of [0, rows) (every frame when rows <= count).
std::vector<int> gplvm_training_frames(int rows, int count);

// Trains on the rows `frames` of `features` (frames x 42). Usage error for bad settings
// or fewer than 2 frames.
Expected<GplvmParams> train_gplvm(const Eigen::Ref<const FeatureMatrix>& features,
                                  const std::vector<int>& frames, const GplvmSettings& settings,
                                  GplvmTrainReport* report = nullptr);

// E (above) and its gradient at the packed parameters [vec(L) column-major (N*q),
// log a, log gamma, log b, log(w - w_min)]; y is the centred N x D training matrix,
// w_min the floor on the white noise (the larger of the settings' two floors).
// For training and the gradient test.
double gplvm_objective(const Eigen::MatrixXd& y, const Eigen::VectorXd& packed, int latent_dims,
                       double min_noise_variance, Eigen::VectorXd* gradient);

// The served form: predictive means and the two terms of -log P at each latent point.
struct GplvmModel {
  Eigen::MatrixXd means;         // N x 42, m_i (metres)
  Eigen::VectorXd inv_two_var;   // N, 1 / (2 sigma_i^2)
  Eigen::VectorXd log_norm;      // N, D/2 log(2 pi sigma_i^2)

  int points() const { return static_cast<int>(means.rows()); }
  // Eq. 6: min over the latent points of -log P(x | l_i), in nats.
  double error(const Eigen::Ref<const Eigen::RowVectorXd>& x) const;
};

// From stored parameters and the behaviour's features (frames x 42). Bad input when
// the parameters do not fit the features (indices out of range, non-finite values,
// a kernel that is not positive definite).
Expected<GplvmModel> build_gplvm_model(const Eigen::Ref<const FeatureMatrix>& features,
                                       const GplvmParams& params);

}  // namespace ps
