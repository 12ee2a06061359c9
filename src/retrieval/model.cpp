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

struct ModelSet::Built {
  Eigen::MatrixXf bases, means, histograms, roots;
  FeatureMatrix sampled, features;
  std::vector<float> lane_bases, lane_probes;
  std::vector<std::int32_t> sample_offsets, ranks;
  std::vector<std::int64_t> feature_offsets;
};

namespace {

std::span<const float> span_of(const Eigen::MatrixXf& m) { return {m.data(), static_cast<std::size_t>(m.size())}; }
std::span<const float> span_of(const FeatureMatrix& m) { return {m.data(), static_cast<std::size_t>(m.size())}; }

}  // namespace

Expected<ModelSet> ModelSet::build(std::vector<RetrievalModel> models,
                                   const RetrievalSettings& settings) {
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  for (std::size_t b = 0; b < models.size(); ++b) {
    if (auto valid = check_model(models[b], fmt::format("behaviour {}", b)); !valid) {
      return valid.take_error();
    }
  }
  auto built = std::make_shared<Built>();
  Built& a = *built;
  ModelSet set;
  const int d = settings.subspace_dims;
  const int n = static_cast<int>(models.size());
  set.size_ = n;
  set.dims_ = d;
  set.samples_ = settings.samples;
  set.seed_ = settings.seed;
  a.bases = Eigen::MatrixXf::Zero(kFeatureDims, static_cast<Eigen::Index>(n) * d);
  a.means.resize(kFeatureDims, n);
  a.histograms.resize(kFeatureDims, n);
  a.sample_offsets.assign(1, 0);
  a.feature_offsets.assign(1, 0);
  std::vector<std::vector<int>> picks(static_cast<std::size_t>(n));
  for (int b = 0; b < n; ++b) {
    RetrievalModel& m = models[static_cast<std::size_t>(b)];
    const int k = std::min(d, m.pca.components());
    a.ranks.push_back(k);
    a.bases.middleCols(static_cast<Eigen::Index>(b) * d, k) = m.pca.basis.leftCols(k);
    // The set's layout is where the metrics read the subspace: the model's own basis
    // goes, so that a large set does not hold every basis twice.
    m.pca.basis.resize(kFeatureDims, 0);
    m.pca.variances.resize(0);
    a.means.col(b) = m.pca.mean;
    a.histograms.col(b) = m.velocity_histogram;
    picks[static_cast<std::size_t>(b)] = sample_frames(static_cast<int>(m.features.rows()),
                                                       settings.samples, behaviour_seed(settings.seed, b));
    a.sample_offsets.push_back(a.sample_offsets.back() +
                               static_cast<int>(picks[static_cast<std::size_t>(b)].size()));
    a.feature_offsets.push_back(a.feature_offsets.back() + m.features.rows());
  }
  a.roots = a.histograms.cwiseSqrt();
  bool any_gplvm = false;
  for (const RetrievalModel& m : models) {
    set.gplvm_.push_back(m.gplvm);
    if (!m.gplvm || m.gplvm->points() < 1) {
      ++set.missing_gplvm_;
      continue;
    }
    const double low = m.gplvm->log_norm.minCoeff();
    set.min_gplvm_log_norm_ = any_gplvm ? std::min(set.min_gplvm_log_norm_, low) : low;
    any_gplvm = true;
  }
  if (!any_gplvm) set.gplvm_.clear();
  a.sampled.resize(a.sample_offsets.back(), kFeatureDims);
  for (int b = 0; b < n; ++b) {
    int row = a.sample_offsets[static_cast<std::size_t>(b)];
    for (int f : picks[static_cast<std::size_t>(b)]) {
      a.sampled.row(row++) = models[static_cast<std::size_t>(b)].features.row(f);
    }
  }
  picks = {};  // before the lane layouts, so that it does not add to the peak
  // Every behaviour's features in one block (each model's freed once copied, so the
  // peak grows by one behaviour), the layout a query file maps.
  a.features.resize(a.feature_offsets.back(), kFeatureDims);
  for (int b = 0; b < n; ++b) {
    FeatureMatrix& f = models[static_cast<std::size_t>(b)].features;
    a.features.middleRows(a.feature_offsets[static_cast<std::size_t>(b)], f.rows()) = f;
    f = FeatureMatrix();
  }
  models = {};
  if (d <= kMaxLaneDims) {
    a.lane_bases.assign(static_cast<std::size_t>((n + kLanes - 1) / kLanes) * kFeatureDims * d * kLanes, 0.0f);
    for (int b = 0; b < n; ++b) {
      float* block = a.lane_bases.data() + static_cast<std::size_t>(b / kLanes) * kFeatureDims * d * kLanes;
      for (int k = 0; k < kFeatureDims; ++k) {
        for (int j = 0; j < d; ++j) block[(k * d + j) * kLanes + b % kLanes] = a.bases(k, static_cast<Eigen::Index>(b) * d + j);
      }
    }
  }
  if (!a.lane_bases.empty()) {
    constexpr int kProbes = kBackwardProbes;
    a.lane_probes.assign(static_cast<std::size_t>((n + kLanes - 1) / kLanes) * kProbes * kFeatureDims * kLanes, 0.0f);
    for (int b = 0; b < n; ++b) {
      const FeatureMatrix probes = spread_rows(
          a.sampled.middleRows(a.sample_offsets[static_cast<std::size_t>(b)],
                               a.sample_offsets[static_cast<std::size_t>(b) + 1] - a.sample_offsets[static_cast<std::size_t>(b)]),
          a.means.col(b), kProbes);
      float* block = a.lane_probes.data() + static_cast<std::size_t>(b / kLanes) * kProbes * kFeatureDims * kLanes;
      for (int p = 0; p < kProbes; ++p) {
        // Fewer frames than probes: the last one again (the bound is a maximum).
        const Eigen::Index r = std::min<Eigen::Index>(p, probes.rows() - 1);
        for (int k = 0; k < kFeatureDims; ++k) block[(p * kFeatureDims + k) * kLanes + b % kLanes] = probes(r, k);
      }
    }
  }
  set.a_ = ModelSetArrays{n, d, settings.samples, settings.seed, span_of(a.bases), span_of(a.means),
                          span_of(a.histograms), span_of(a.roots), a.lane_bases, a.lane_probes,
                          span_of(a.sampled), a.sample_offsets, a.ranks, span_of(a.features), a.feature_offsets};
  set.owner_ = std::move(built);
  return set;
}

Expected<ModelSet> ModelSet::view(const ModelSetArrays& a, std::shared_ptr<const void> owner) {
  const auto bad = [](std::string_view what) {
    return make_error(ErrorKind::bad_input, "model set arrays: {}", what);
  };
  if (a.size < 0 || a.dims < 1 || a.dims > kFeatureDims || a.samples < 1) return bad("bad size, dimensions or samples");
  const auto n = static_cast<std::size_t>(a.size), d = static_cast<std::size_t>(a.dims), f = static_cast<std::size_t>(kFeatureDims);
  const std::size_t blocks = (n + kLanes - 1) / kLanes;
  if (a.bases.size() != f * n * d || a.means.size() != f * n || a.histograms.size() != f * n ||
      a.roots.size() != f * n || a.ranks.size() != n || a.sample_offsets.size() != n + 1 ||
      a.feature_offsets.size() != n + 1 || a.sampled.size() % f != 0 || a.features.size() % f != 0) {
    return bad("sizes do not agree");
  }
  const bool lanes = a.dims <= kMaxLaneDims;
  if (a.lane_bases.size() != (lanes ? blocks * f * d * kLanes : 0) ||
      a.lane_probes.size() != (lanes ? blocks * kBackwardProbes * f * kLanes : 0)) {
    return bad("lane layouts do not agree");
  }
  // Offsets ascending within their arrays, at least one frame each, so no accessor
  // reads outside them.
  if (a.sample_offsets[0] != 0 || a.feature_offsets[0] != 0 ||
      static_cast<std::size_t>(a.sample_offsets[n]) != a.sampled.size() / f ||
      static_cast<std::size_t>(a.feature_offsets[n]) != a.features.size() / f) {
    return bad("offsets do not span their arrays");
  }
  for (std::size_t b = 0; b < n; ++b) {
    if (a.sample_offsets[b + 1] <= a.sample_offsets[b] || a.feature_offsets[b + 1] <= a.feature_offsets[b] ||
        a.ranks[b] < 0 || a.ranks[b] > a.dims) {
      return bad(fmt::format("behaviour {}: offsets or rank out of range", b));
    }
  }
  ModelSet set;
  set.a_ = a;
  set.owner_ = std::move(owner);
  set.size_ = a.size;
  set.dims_ = a.dims;
  set.samples_ = a.samples;
  set.seed_ = a.seed;
  set.missing_gplvm_ = a.size;
  return set;
}

ModelSetArrays ModelSet::arrays() const { return a_; }

ModelView ModelSet::model(int b) const {
  const auto i = static_cast<std::size_t>(b);
  const std::int64_t first = a_.feature_offsets[i];
  return ModelView{
      Eigen::Map<const FeatureMatrix>(a_.features.data() + first * kFeatureDims, a_.feature_offsets[i + 1] - first,
                                      kFeatureDims),
      Eigen::Map<const Eigen::VectorXf>(a_.means.data() + i * kFeatureDims, kFeatureDims),
      Eigen::Map<const Eigen::VectorXf>(a_.histograms.data() + i * kFeatureDims, kFeatureDims),
      gplvm_.empty() ? nullptr : gplvm_[i].get()};
}

RetrievalModel ModelSet::as_query(int b) const {
  const ModelView view = model(b);
  RetrievalModel query;
  query.features = view.features;
  query.pca.basis = bases().middleCols(static_cast<Eigen::Index>(b) * dims_, rank(b));
  query.pca.mean = view.mean;
  query.velocity_histogram = view.velocity_histogram;
  if (!gplvm_.empty()) query.gplvm = gplvm_[static_cast<std::size_t>(b)];
  return query;
}

}  // namespace ps
