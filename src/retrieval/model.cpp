#include "retrieval/model.hpp"

#include <algorithm>
#include <numeric>

#include "features/velocity_histogram.hpp"
#include "retrieval/subspace_error.hpp"

namespace ps {

namespace {

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

RetrievalModel make_model(FeatureMatrix features, int components) {
  RetrievalModel model;
  model.pca = fit_pca(features, components);
  model.velocity_histogram = joint_velocity_histogram(features);
  model.features = std::move(features);
  return model;
}

Status check_model(const RetrievalModel& model, std::string_view what) {
  if (model.features.cols() != kFeatureDims || model.features.rows() < 1) {
    return make_error(ErrorKind::usage, "{}: features must be frames x {} with at least one frame, got {} x {}",
                      what, kFeatureDims, model.features.rows(), model.features.cols());
  }
  if (!model.features.allFinite()) {
    return make_error(ErrorKind::usage, "{}: features contain a non-finite value", what);
  }
  if (model.pca.dims() != kFeatureDims || model.pca.basis.rows() != kFeatureDims ||
      model.pca.components() < 1 || !model.pca.basis.allFinite() || !model.pca.mean.allFinite()) {
    return make_error(ErrorKind::usage, "{}: PCA model must have {} dimensions and a basis", what,
                      kFeatureDims);
  }
  if (model.velocity_histogram.size() != kFeatureDims || !model.velocity_histogram.allFinite() ||
      model.velocity_histogram.minCoeff() < 0) {
    return make_error(ErrorKind::usage, "{}: velocity histogram must have {} non-negative entries",
                      what, kFeatureDims);
  }
  if (const auto& g = model.gplvm; g) {
    const bool fits = g->means.cols() == kFeatureDims && g->points() >= 1 &&
                      g->inv_two_var.size() == g->points() && g->log_norm.size() == g->points() &&
                      g->means.allFinite() && g->inv_two_var.allFinite() && g->log_norm.allFinite();
    if (!fits) {
      return make_error(ErrorKind::usage, "{}: GP-LVM model must have {} x N means and N variances",
                        what, kFeatureDims);
    }
  }
  return ok();
}

std::vector<int> sample_frames(int frames, int count, std::uint64_t seed) {
  std::vector<int> all(static_cast<std::size_t>(std::max(frames, 0)));
  std::iota(all.begin(), all.end(), 0);
  if (frames <= count) return all;
  std::uint64_t state = seed;
  for (int i = 0; i < count; ++i) {
    // Multiply-shift maps 32 random bits onto [0, frames - i) (frames < 2^31).
    const auto range = static_cast<std::uint64_t>(frames - i);
    const auto pick = static_cast<int>((range * (splitmix64(state) >> 32)) >> 32);
    std::swap(all[static_cast<std::size_t>(i)], all[static_cast<std::size_t>(i + pick)]);
  }
  all.resize(static_cast<std::size_t>(count));
  std::sort(all.begin(), all.end());
  return all;
}

std::uint64_t behaviour_seed(std::uint64_t seed, int b) {
  std::uint64_t state = seed ^ (0xd1b54a32d192ed03ULL * (static_cast<std::uint64_t>(b) + 1));
  return splitmix64(state);
}

Expected<ModelSet> ModelSet::build(std::vector<RetrievalModel> models,
                                   const RetrievalSettings& settings) {
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  for (std::size_t b = 0; b < models.size(); ++b) {
    if (auto valid = check_model(models[b], fmt::format("behaviour {}", b)); !valid) {
      return valid.take_error();
    }
  }
  ModelSet set;
  const int d = settings.subspace_dims;
  const int n = static_cast<int>(models.size());
  set.dims_ = d;
  set.samples_ = settings.samples;
  set.seed_ = settings.seed;
  set.bases_ = Eigen::MatrixXf::Zero(kFeatureDims, static_cast<Eigen::Index>(n) * d);
  set.means_.resize(kFeatureDims, n);
  set.histograms_.resize(kFeatureDims, n);
  set.sample_offsets_.assign(1, 0);
  std::vector<std::vector<int>> picks(static_cast<std::size_t>(n));
  for (int b = 0; b < n; ++b) {
    RetrievalModel& m = models[static_cast<std::size_t>(b)];
    const int k = std::min(d, m.pca.components());
    set.ranks_.push_back(k);
    set.bases_.middleCols(static_cast<Eigen::Index>(b) * d, k) = m.pca.basis.leftCols(k);
    // The set's layout is where the metrics read the subspace: the model keeps only
    // its mean, so that a large set does not hold every basis twice.
    m.pca.basis.resize(kFeatureDims, 0);
    m.pca.variances.resize(0);
    set.means_.col(b) = m.pca.mean;
    set.histograms_.col(b) = m.velocity_histogram;
    picks[static_cast<std::size_t>(b)] = sample_frames(static_cast<int>(m.features.rows()),
                                                       settings.samples, behaviour_seed(settings.seed, b));
    set.sample_offsets_.push_back(set.sample_offsets_.back() +
                                  static_cast<int>(picks[static_cast<std::size_t>(b)].size()));
  }
  set.roots_ = set.histograms_.cwiseSqrt();
  bool any_gplvm = false;
  for (const RetrievalModel& m : models) {
    if (!m.gplvm || m.gplvm->points() < 1) {
      ++set.missing_gplvm_;
      continue;
    }
    const double low = m.gplvm->log_norm.minCoeff();
    set.min_gplvm_log_norm_ = any_gplvm ? std::min(set.min_gplvm_log_norm_, low) : low;
    any_gplvm = true;
  }
  set.sampled_.resize(set.sample_offsets_.back(), kFeatureDims);
  for (int b = 0; b < n; ++b) {
    int row = set.sample_offsets_[static_cast<std::size_t>(b)];
    for (int f : picks[static_cast<std::size_t>(b)]) {
      set.sampled_.row(row++) = models[static_cast<std::size_t>(b)].features.row(f);
    }
  }
  picks = {};  // before the lane layouts, so that it does not add to the peak
  if (d <= kMaxLaneDims) {
    set.lane_bases_.assign(static_cast<std::size_t>((n + kLanes - 1) / kLanes) * kFeatureDims * d * kLanes, 0.0f);
    for (int b = 0; b < n; ++b) {
      float* block = set.lane_bases_.data() + static_cast<std::size_t>(b / kLanes) * kFeatureDims * d * kLanes;
      for (int k = 0; k < kFeatureDims; ++k) {
        for (int j = 0; j < d; ++j) block[(k * d + j) * kLanes + b % kLanes] = set.bases_(k, static_cast<Eigen::Index>(b) * d + j);
      }
    }
  }
  if (!set.lane_bases_.empty()) {
    constexpr int kProbes = kBackwardProbes;
    set.lane_probes_.assign(static_cast<std::size_t>((n + kLanes - 1) / kLanes) * kProbes * kFeatureDims * kLanes, 0.0f);
    for (int b = 0; b < n; ++b) {
      const FeatureMatrix probes = spread_rows(
          set.sampled_.middleRows(set.sample_offsets_[static_cast<std::size_t>(b)],
                                  set.sample_offsets_[static_cast<std::size_t>(b) + 1] - set.sample_offsets_[static_cast<std::size_t>(b)]),
          set.means_.col(b), kProbes);
      float* block = set.lane_probes_.data() + static_cast<std::size_t>(b / kLanes) * kProbes * kFeatureDims * kLanes;
      for (int p = 0; p < kProbes; ++p) {
        // Fewer frames than probes: the last one again (the bound is a maximum).
        const Eigen::Index r = std::min<Eigen::Index>(p, probes.rows() - 1);
        for (int k = 0; k < kFeatureDims; ++k) block[(p * kFeatureDims + k) * kLanes + b % kLanes] = probes(r, k);
      }
    }
  }
  set.models_ = std::move(models);
  return set;
}

RetrievalModel ModelSet::as_query(int b) const {
  RetrievalModel query = model(b);
  query.pca.basis = bases_.middleCols(static_cast<Eigen::Index>(b) * dims_, rank(b));
  query.pca.mean = means_.col(b);
  return query;
}

}  // namespace ps
