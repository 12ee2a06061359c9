#include "retrieval/reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "features/velocity_histogram.hpp"
#include "retrieval/dtw.hpp"

namespace ps {

namespace {

Eigen::VectorXd root_weights(const Eigen::VectorXf* weights) {
  return weights ? Eigen::VectorXd(weights->cast<double>().cwiseSqrt()) : Eigen::VectorXd::Ones(kFeatureDims);
}

// Eq. 1 with every dimension scaled by sqrt(w), for each listed row: distance of x to
// the affine subspace mean + span(basis), by an explicit projector.
double max_error(const Eigen::Ref<const FeatureMatrix>& frames, const std::vector<int>& rows, const Eigen::MatrixXd& basis,
                 const Eigen::VectorXd& mean, const Eigen::VectorXd& root) {
  const Eigen::MatrixXd h = root.asDiagonal() * basis;
  const Eigen::MatrixXd projector = h * h.completeOrthogonalDecomposition().pseudoInverse();
  double worst = 0.0;
  for (int r : rows) {
    const Eigen::VectorXd centred = root.cwiseProduct(frames.row(r).transpose().cast<double>() - mean);
    worst = std::max(worst, (centred - projector * centred).norm());
  }
  return worst;
}

std::vector<int> all_rows(const Eigen::Ref<const FeatureMatrix>& frames) {
  return sample_frames(static_cast<int>(frames.rows()), static_cast<int>(frames.rows()), 0);
}

Eigen::MatrixXd subspace(const PcaModel& pca, int d) {
  return pca.basis.leftCols(std::min(d, pca.components())).cast<double>();
}

}  // namespace

double reference_distance(std::string_view metric, const RetrievalModel& query, const ModelSet& set,
                          int b, const RetrievalSettings& settings, const Eigen::VectorXf* weights) {
  const ModelView target = set.model(b);
  const int d = settings.subspace_dims;
  const Eigen::VectorXd root = root_weights(weights);
  // The behaviour's subspace as the set keeps it (its model keeps only the mean).
  const Eigen::MatrixXd h = set.bases().middleCols(static_cast<Eigen::Index>(b) * set.subspace_dims(),
                                                   std::min(d, set.rank(b))).cast<double>();
  const Eigen::MatrixXd q = subspace(query.pca, d);
  const Eigen::VectorXd hm = target.mean.cast<double>(), qm = query.pca.mean.cast<double>();
  if (metric == "sm-pca") return max_error(query.features, all_rows(query.features), h, hm, root);
  if (metric == "dspm-pca") {
    const int nq = static_cast<int>(query.features.rows()), nh = static_cast<int>(target.features.rows());
    const auto qrows = settings.exact ? all_rows(query.features) : sample_frames(nq, settings.samples, settings.seed);
    const auto hrows = settings.exact ? all_rows(target.features)
                                      : sample_frames(nh, settings.samples, behaviour_seed(settings.seed, b));
    return std::max(max_error(query.features, qrows, h, hm, root), max_error(target.features, hrows, q, qm, root));
  }
  if (metric == "msm") {
    // Orthonormal bases of the two (scaled) subspaces; the largest eigenvalue of
    // H^T Q Q^T H is the squared cosine of the first canonical angle.
    auto orthonormal = [&](const Eigen::MatrixXd& basis) {
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(root.asDiagonal() * basis, Eigen::ComputeThinU);
      return Eigen::MatrixXd(svd.matrixU());
    };
    const Eigen::MatrixXd oq = orthonormal(q), oh = orthonormal(h);
    const Eigen::MatrixXd m = oh.transpose() * oq * oq.transpose() * oh;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(m);
    return 1.0 - std::clamp(solver.eigenvalues().maxCoeff(), 0.0, 1.0);
  }
  if (metric == "dtw") {
    const Eigen::Index n = query.features.rows(), m = target.features.rows();
    const DtwBand band = dtw_band(static_cast<int>(n), static_cast<int>(m), settings.dtw_band);
    constexpr double kInf = std::numeric_limits<double>::infinity();
    Eigen::MatrixXd g = Eigen::MatrixXd::Constant(n, m, kInf);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = band.lo[static_cast<std::size_t>(i)]; j <= band.hi[static_cast<std::size_t>(i)]; ++j) {
        const double c = root.cwiseProduct((query.features.row(i) - target.features.row(j)).transpose().cast<double>()).norm();
        if (i == 0 && j == 0) {
          g(i, j) = 2 * c;
          continue;
        }
        double v = kInf;
        if (i > 0) v = std::min(v, g(i - 1, j) + c);
        if (j > 0) v = std::min(v, g(i, j - 1) + c);
        if (i > 0 && j > 0) v = std::min(v, g(i - 1, j - 1) + 2 * c);
        g(i, j) = v;
      }
    }
    return g(n - 1, m - 1) / static_cast<double>(n + m);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

Expected<std::vector<Match>> reference_rank(std::string_view metric, const RetrievalModel& query,
                                            const ModelSet& set, const RetrievalSettings& settings,
                                            const RankOptions& options) {
  if (metric != "sm-pca" && metric != "dspm-pca" && metric != "msm" && metric != "dtw") {
    return make_error(ErrorKind::usage, "unknown metric '{}'", metric);
  }
  const Eigen::VectorXf* weights = options.weights.size() ? &options.weights : nullptr;
  const double alpha = metric == "msm" ? settings.msm_alpha : settings.alpha;
  std::vector<Match> all;
  for (int b = 0; b < set.size(); ++b) {
    Match match;
    match.index = b;
    match.distance = reference_distance(metric, query, set, b, settings, weights);
    if (options.jvh) {
      const Eigen::VectorXf w = weights ? *weights : Eigen::VectorXf::Ones(kFeatureDims);
      match.similarity = histogram_similarity(query.velocity_histogram.cwiseProduct(w),
                                              set.model(b).velocity_histogram.cwiseProduct(w));
      match.score = -alpha * match.distance * match.distance + log_jvh_probability(match.similarity);
    } else {
      match.score = -match.distance;
    }
    all.push_back(match);
  }
  std::sort(all.begin(), all.end(), [](const Match& a, const Match& b) {
    return a.score != b.score ? a.score > b.score : a.index < b.index;
  });
  if (options.top_n > 0 && all.size() > static_cast<std::size_t>(options.top_n)) {
    all.resize(static_cast<std::size_t>(options.top_n));
  }
  return all;
}

}  // namespace ps
