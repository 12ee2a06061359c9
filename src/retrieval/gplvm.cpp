// GP-LVM training (eq. 4 with L-BFGS) and the predictive terms of eq. 5 and 6; the
// maths is in gplvm.hpp.
#include "retrieval/gplvm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <LBFGS.h>

namespace ps {

namespace {

constexpr int kKernelParams = 4;
constexpr Eigen::Index kMaxFloorGap = 2;  // frames; see motion_noise_floor

struct Kernel {
  double a, gamma, b, w;
};

Kernel unpack_kernel(const Eigen::VectorXd& packed, Eigen::Index offset, double min_noise) {
  return Kernel{std::exp(packed(offset)), std::exp(packed(offset + 1)), std::exp(packed(offset + 2)),
                min_noise + std::exp(packed(offset + 3))};
}

// N x N squared latent distances.
Eigen::MatrixXd squared_distances(const Eigen::MatrixXd& latent) {
  const Eigen::VectorXd norms = latent.rowwise().squaredNorm();
  Eigen::MatrixXd r2 = (-2.0 * latent * latent.transpose()).colwise() + norms;
  r2.rowwise() += norms.transpose();
  return r2.cwiseMax(0.0);
}

Eigen::MatrixXd centred_rows(const Eigen::Ref<const FeatureMatrix>& features,
                             const std::vector<int>& frames, Eigen::RowVectorXd* mean) {
  Eigen::MatrixXd y(static_cast<Eigen::Index>(frames.size()), features.cols());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    y.row(static_cast<Eigen::Index>(i)) = features.row(frames[i]).cast<double>();
  }
  *mean = y.colwise().mean();
  y.rowwise() -= *mean;
  return y;
}

}  // namespace

double motion_noise_floor(const Eigen::Ref<const FeatureMatrix>& features, const std::vector<int>& frames) {
  const Eigen::Index rows = features.rows();
  if (frames.empty() || rows < 2) return 0.0;
  // At most 2: a long behaviour's sparse training frames would otherwise make a
  // tolerant (wide) model that outscores every specific one under SM.
  const auto gap = std::clamp<Eigen::Index>(
      std::lround(static_cast<double>(rows) / static_cast<double>(frames.size())), 1, kMaxFloorGap);
  if (gap >= rows) return 0.0;
  const Eigen::Index pairs = rows - gap;
  const double total = (features.bottomRows(pairs) - features.topRows(pairs)).cast<double>().squaredNorm();
  return total / static_cast<double>(pairs * features.cols()) / 4.0;
}

Status GplvmSettings::validate() const {
  if (latent_dims < 1 || latent_dims > 10) {
    return make_error(ErrorKind::usage, "GP-LVM latent dimensions must be in [1, 10], got {}",
                      latent_dims);
  }
  if (frames < 2 || frames > 2000) {
    return make_error(ErrorKind::usage, "GP-LVM training frames must be in [2, 2000], got {}", frames);
  }
  if (iterations < 1 || iterations > 100000) {
    return make_error(ErrorKind::usage, "GP-LVM iterations must be in [1, 100000], got {}",
                      iterations);
  }
  if (!std::isfinite(min_noise_variance) || min_noise_variance <= 0) {
    return make_error(ErrorKind::usage, "GP-LVM noise floor must be positive, got {}",
                      min_noise_variance);
  }
  if (!std::isfinite(motion_floor) || motion_floor < 0 || motion_floor > 100) {
    return make_error(ErrorKind::usage, "GP-LVM motion floor must be in [0, 100], got {}",
                      motion_floor);
  }
  return ok();
}

std::vector<int> gplvm_training_frames(int rows, int count) {
  std::vector<int> out;
  if (rows <= count) {
    for (int i = 0; i < rows; ++i) out.push_back(i);
    return out;
  }
  // Evenly spaced in time: a random draw can leave gaps in the trajectory, and the
  // eq. 6 minimum only looks at the learned points.
  for (int i = 0; i < count; ++i) {
    out.push_back(static_cast<int>(std::lround(static_cast<double>(i) * (rows - 1) / (count - 1))));
  }
  return out;
}

double gplvm_objective(const Eigen::MatrixXd& y, const Eigen::VectorXd& packed, int latent_dims,
                       double min_noise_variance, Eigen::VectorXd* gradient) {
  const Eigen::Index n = y.rows();
  const double d = static_cast<double>(y.cols());
  const Eigen::Map<const Eigen::MatrixXd> latent(packed.data(), n, latent_dims);
  const Kernel k = unpack_kernel(packed, n * latent_dims, min_noise_variance);
  const Eigen::MatrixXd r2 = squared_distances(latent);
  const Eigen::MatrixXd rbf = k.a * (-0.5 * k.gamma * r2).array().exp().matrix();
  Eigen::MatrixXd kmat = rbf.array() + k.b;
  kmat.diagonal().array() += k.w;
  const Eigen::LLT<Eigen::MatrixXd> llt(kmat);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd inv = llt.solve(Eigen::MatrixXd::Identity(n, n));
  const Eigen::MatrixXd a = inv * y;  // K^-1 Y
  const double log_det = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
  const double value = 0.5 * d * log_det + 0.5 * y.cwiseProduct(a).sum() +
                       0.5 * static_cast<double>(n) * d * std::log(2.0 * std::numbers::pi) +
                       0.5 * latent.squaredNorm();
  if (gradient != nullptr) {
    gradient->resize(packed.size());
    const Eigen::MatrixXd g = 0.5 * (d * inv - a * a.transpose());
    const Eigen::MatrixXd p = g.cwiseProduct(rbf);
    Eigen::Map<Eigen::MatrixXd> dlatent(gradient->data(), n, latent_dims);
    dlatent = -2.0 * k.gamma * (p.rowwise().sum().asDiagonal() * latent - p * latent) + latent;
    const Eigen::Index o = n * latent_dims;
    (*gradient)(o) = p.sum();
    (*gradient)(o + 1) = -0.5 * k.gamma * p.cwiseProduct(r2).sum();
    (*gradient)(o + 2) = k.b * g.sum();
    (*gradient)(o + 3) = (k.w - min_noise_variance) * g.trace();
  }
  return value;
}

Expected<GplvmParams> train_gplvm(const Eigen::Ref<const FeatureMatrix>& features,
                                  const std::vector<int>& frames, const GplvmSettings& settings,
                                  GplvmTrainReport* report) {
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  if (frames.size() < 2) {
    return make_error(ErrorKind::usage, "a GP-LVM needs at least 2 frames, got {}", frames.size());
  }
  for (int f : frames) {
    if (f < 0 || f >= features.rows()) {
      return make_error(ErrorKind::usage, "GP-LVM training frame {} is outside [0, {})", f,
                        features.rows());
    }
  }
  Eigen::RowVectorXd mean;
  const Eigen::MatrixXd y = centred_rows(features, frames, &mean);
  const Eigen::Index n = y.rows();
  const int q = settings.latent_dims;
  const double floor = std::max(settings.min_noise_variance,
                                settings.motion_floor * motion_noise_floor(features, frames));

  // PCA initialisation, each latent dimension scaled to unit variance (directions
  // without variance stay at 0).
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(y.transpose() * y / static_cast<double>(n));
  Eigen::MatrixXd latent = Eigen::MatrixXd::Zero(n, q);
  const Eigen::Index dims = y.cols();
  for (int j = 0; j < q && j < dims; ++j) {
    const double variance = eig.eigenvalues()(dims - 1 - j);
    if (variance > 1e-12) latent.col(j) = y * eig.eigenvectors().col(dims - 1 - j) / std::sqrt(variance);
  }
  const double signal = std::max(y.squaredNorm() / static_cast<double>(n * dims), 1e-8);
  Eigen::VectorXd packed(n * q + kKernelParams);
  packed.head(n * q) = Eigen::Map<const Eigen::VectorXd>(latent.data(), n * q);
  packed(n * q) = std::log(signal);
  packed(n * q + 1) = std::log(1.0);
  packed(n * q + 2) = std::log(1e-3 * signal);
  packed(n * q + 3) = std::log(std::max(0.05 * signal, floor));

  // The functor remembers the best point it saw: LBFGSpp throws when a line search
  // fails (typically at convergence, in the last digits), and we keep that point.
  struct Objective {
    const Eigen::MatrixXd& y;
    int q;
    double floor;
    double best = std::numeric_limits<double>::infinity();
    Eigen::VectorXd best_x;
    std::vector<double>* history;
    double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& grad) {
      const double value = gplvm_objective(y, x, q, floor, &grad);
      if (!std::isfinite(value)) {
        grad.setZero();
        return std::numeric_limits<double>::max();
      }
      if (value < best) {
        best = value;
        best_x = x;
        if (history) history->push_back(value);
      }
      return value;
    }
  };
  GplvmTrainReport local;
  GplvmTrainReport& out = report ? *report : local;
  out.history.clear();
  Objective objective{y, q, floor, std::numeric_limits<double>::infinity(), {},
                      &out.history};
  LBFGSpp::LBFGSParam<double> param;
  param.max_iterations = settings.iterations;
  param.epsilon = 1e-6;
  param.past = 5;
  param.delta = 1e-7;
  LBFGSpp::LBFGSSolver<double> solver(param);
  Eigen::VectorXd x = packed;
  Eigen::VectorXd grad(packed.size());
  out.initial_objective = gplvm_objective(y, packed, q, floor, nullptr);
  try {
    double fx = 0;
    out.iterations = solver.minimize(objective, x, fx);
  } catch (const std::exception&) {
    out.iterations = settings.iterations;  // line search gave up; keep the best point
  }
  if (objective.best_x.size() == 0 || !std::isfinite(objective.best)) {
    return make_error(ErrorKind::internal, "GP-LVM training found no finite likelihood");
  }
  x = objective.best_x;
  out.final_objective = objective.best;

  GplvmParams params;
  params.frames = frames;
  params.latent = Eigen::Map<const Eigen::MatrixXd>(x.data(), n, q);
  const Kernel k = unpack_kernel(x, n * q, floor);
  params.rbf_variance = k.a;
  params.inverse_width = k.gamma;
  params.bias_variance = k.b;
  params.noise_variance = k.w;
  params.log_likelihood = -(objective.best - 0.5 * params.latent.squaredNorm());
  return params;
}

double GplvmModel::error(const Eigen::Ref<const Eigen::RowVectorXd>& x) const {
  const Eigen::VectorXd dist2 = (means.rowwise() - x).rowwise().squaredNorm();
  return (log_norm + inv_two_var.cwiseProduct(dist2)).minCoeff();
}

Expected<GplvmModel> build_gplvm_model(const Eigen::Ref<const FeatureMatrix>& features,
                                       const GplvmParams& params) {
  const auto n = static_cast<Eigen::Index>(params.frames.size());
  auto bad = [](std::string_view why) { return make_error(ErrorKind::bad_input, "GP-LVM model: {}", why); };
  if (n < 2 || params.latent.rows() != n || params.latent.cols() < 1) return bad("shapes disagree");
  for (int f : params.frames) {
    if (f < 0 || f >= features.rows()) return bad("a training frame is outside the behaviour");
  }
  const double kernel[] = {params.rbf_variance, params.inverse_width, params.bias_variance,
                           params.noise_variance};
  if (!params.latent.allFinite() ||
      std::any_of(std::begin(kernel), std::end(kernel), [](double v) { return !std::isfinite(v) || v < 0; }) ||
      params.noise_variance <= 0) {
    return bad("non-finite or negative parameters");
  }
  Eigen::RowVectorXd mean;
  const Eigen::MatrixXd y = centred_rows(features, params.frames, &mean);
  const Eigen::MatrixXd r2 = squared_distances(params.latent);
  Eigen::MatrixXd kmat = (params.rbf_variance * (-0.5 * params.inverse_width * r2).array().exp()).matrix();
  kmat.array() += params.bias_variance;
  kmat.diagonal().array() += params.noise_variance;
  const Eigen::LLT<Eigen::MatrixXd> llt(kmat);
  if (llt.info() != Eigen::Success) return bad("kernel matrix is not positive definite");
  const Eigen::MatrixXd inv = llt.solve(Eigen::MatrixXd::Identity(n, n));
  const double w = params.noise_variance;
  GplvmModel model;
  model.means = (y - w * (inv * y)).rowwise() + mean;
  const Eigen::VectorXd variance =
      (w * (2.0 - w * inv.diagonal().array())).cwiseMax(w).matrix();
  const double d = static_cast<double>(y.cols());
  model.inv_two_var = (0.5 / variance.array()).matrix();
  model.log_norm = (0.5 * d * (2.0 * std::numbers::pi * variance.array()).log()).matrix();
  return model;
}

}  // namespace ps
