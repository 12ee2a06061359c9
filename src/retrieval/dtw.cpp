// dtw: dynamic time warping between the query's and the behaviour's feature
// sequences. Frame cost: (weighted) Euclidean distance; symmetric step pattern
// (diagonal steps count twice, the first cell twice) normalised by n + m, so the
// distance is a mean frame distance in metres and DTW(x, x) = 0.
//
// Band: cell (i, j) is allowed when |i/(n-1) - j/(m-1)| * max(n-1, m-1) <= r, r the
// band fraction times the longer length (widened until a path exists), evaluated in
// integers so DTW(a, b) = DTW(b, a) exactly. Lower bound (LB_Keogh style): every path
// visits every row i with weight >= 1, at a cell no closer than the box spanned by the
// behaviour's frames in row i's band; the row boxes also abandon the warping early.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "retrieval/dtw.hpp"
#include "retrieval/metric.hpp"

namespace ps {

namespace {

using Row = Eigen::Matrix<float, 1, kFeatureDims>;

float frame_cost(const float* a, const float* b, const Eigen::VectorXf* w) {
  const Eigen::Map<const Row> x(a), y(b);
  if (w == nullptr) return (x - y).norm();
  return std::sqrt((x - y).cwiseAbs2().dot(w->transpose()));
}

}  // namespace

DtwBand dtw_band(int n, int m, double band) {
  DtwBand out;
  out.lo.assign(static_cast<std::size_t>(n), 0);
  out.hi.assign(static_cast<std::size_t>(n), m - 1);
  if (band >= 1.0 || n < 2 || m < 2) return out;
  const std::int64_t a = n - 1, b = m - 1, longer = std::max(a, b);
  std::int64_t r = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(band * std::max(n, m))));
  for (;; ++r) {
    const std::int64_t reach = r * a * b / longer;  // |i*b - j*a| <= reach
    bool connected = true;
    for (std::int64_t i = 0; i < n; ++i) {
      const std::int64_t low = i * b - reach, high = i * b + reach;
      const std::int64_t lo = low <= 0 ? 0 : (low + a - 1) / a;
      const std::int64_t hi = std::min<std::int64_t>(b, high / a);
      out.lo[static_cast<std::size_t>(i)] = static_cast<int>(lo);
      out.hi[static_cast<std::size_t>(i)] = static_cast<int>(hi);
      if (i > 0 && lo > out.hi[static_cast<std::size_t>(i) - 1] + 1) connected = false;
    }
    if (connected) return out;
  }
}

std::vector<double> dtw_row_bounds(const Eigen::Ref<const FeatureMatrix>& query,
                                   const Eigen::Ref<const FeatureMatrix>& target,
                                   const DtwBand& band, const Eigen::VectorXf* weights) {
  const int n = static_cast<int>(query.rows());
  const int m = static_cast<int>(target.rows());
  int width = 1;
  for (int i = 0; i < n; ++i) {
    width = std::max(width, band.hi[static_cast<std::size_t>(i)] - band.lo[static_cast<std::size_t>(i)] + 1);
  }
  width = std::min(width, m);
  // van Herk / Gil-Werman: running min/max from each block's start (prefix) and to its
  // end (suffix); a window of `width` frames is covered by one suffix and one prefix.
  FeatureMatrix pre_lo(m, kFeatureDims), pre_hi(m, kFeatureDims), suf_lo(m, kFeatureDims),
      suf_hi(m, kFeatureDims);
  for (int j = 0; j < m; ++j) {
    if (j % width == 0) {
      pre_lo.row(j) = pre_hi.row(j) = target.row(j);
    } else {
      pre_lo.row(j) = pre_lo.row(j - 1).cwiseMin(target.row(j));
      pre_hi.row(j) = pre_hi.row(j - 1).cwiseMax(target.row(j));
    }
  }
  for (int j = m - 1; j >= 0; --j) {
    if (j == m - 1 || (j + 1) % width == 0) {
      suf_lo.row(j) = suf_hi.row(j) = target.row(j);
    } else {
      suf_lo.row(j) = suf_lo.row(j + 1).cwiseMin(target.row(j));
      suf_hi.row(j) = suf_hi.row(j + 1).cwiseMax(target.row(j));
    }
  }
  std::vector<double> rows(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const int start = std::min(band.lo[static_cast<std::size_t>(i)], m - width);
    const int end = start + width - 1;  // window [start, end] contains row i's band
    Row lower = suf_lo.row(start), upper = suf_hi.row(start);
    if (start % width != 0) {
      lower = lower.cwiseMin(pre_lo.row(end));
      upper = upper.cwiseMax(pre_hi.row(end));
    }
    const Row x = query.row(i);
    const Row gap = (x - upper).cwiseMax(lower - x).cwiseMax(0.0f);
    const float d2 = weights ? gap.cwiseAbs2().dot(weights->transpose()) : gap.squaredNorm();
    // Shave a float rounding margin so the bound stays below the exact cost.
    rows[static_cast<std::size_t>(i)] = std::max(0.0, std::sqrt(static_cast<double>(d2)) * (1.0 - 1e-5));
  }
  return rows;
}

double dtw_warp(const Eigen::Ref<const FeatureMatrix>& query,
                const Eigen::Ref<const FeatureMatrix>& target, const DtwBand& band,
                const Eigen::VectorXf* weights, const std::vector<double>* row_bounds,
                double abandon_above) {
  const int n = static_cast<int>(query.rows());
  const int m = static_cast<int>(target.rows());
  if (n == 0 || m == 0) return std::numeric_limits<double>::infinity();
  const double norm = n + m;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> tail(static_cast<std::size_t>(n) + 1, 0.0);
  if (row_bounds != nullptr) {
    for (int i = n - 1; i >= 0; --i) {
      tail[static_cast<std::size_t>(i)] = tail[static_cast<std::size_t>(i) + 1] + (*row_bounds)[static_cast<std::size_t>(i)];
    }
  }
  std::vector<double> prev(static_cast<std::size_t>(m), kInf), cur(static_cast<std::size_t>(m), kInf);
  const double limit = abandon_above * norm;
  int prev_lo = 0, prev_hi = -1;
  for (int i = 0; i < n; ++i) {
    const int lo = band.lo[static_cast<std::size_t>(i)], hi = band.hi[static_cast<std::size_t>(i)];
    const float* x = query.row(i).data();
    double row_min = kInf;
    for (int j = lo; j <= hi; ++j) {
      const double c = frame_cost(x, target.row(j).data(), weights);
      double g;
      if (i == 0 && j == 0) {
        g = 2.0 * c;
      } else {
        const double up = (j >= prev_lo && j <= prev_hi) ? prev[static_cast<std::size_t>(j)] : kInf;
        const double diag = (j - 1 >= prev_lo && j - 1 <= prev_hi) ? prev[static_cast<std::size_t>(j) - 1] : kInf;
        const double left = j > lo ? cur[static_cast<std::size_t>(j) - 1] : kInf;
        g = std::min({up + c, left + c, diag + 2.0 * c});
      }
      cur[static_cast<std::size_t>(j)] = g;
      row_min = std::min(row_min, g);
    }
    if (row_min + tail[static_cast<std::size_t>(i) + 1] > limit) {
      return (row_min + tail[static_cast<std::size_t>(i) + 1]) / norm;
    }
    std::swap(prev, cur);
    prev_lo = lo;
    prev_hi = hi;
  }
  return prev[static_cast<std::size_t>(m) - 1] / norm;
}

double dtw_distance(const Eigen::Ref<const FeatureMatrix>& a, const Eigen::Ref<const FeatureMatrix>& b,
                    double band, const Eigen::VectorXf* weights) {
  const DtwBand cells = dtw_band(static_cast<int>(a.rows()), static_cast<int>(b.rows()), band);
  return dtw_warp(a, b, cells, weights, nullptr, std::numeric_limits<double>::infinity());
}

namespace {

class DtwQuery final : public PreparedQuery {
 public:
  DtwQuery(const RetrievalModel& query, const ModelSet& set, const Eigen::VectorXf* weights, double band)
      : set_(set), query_(query.features), band_(band), rows_(static_cast<std::size_t>(set.size())) {
    if (weights != nullptr) weights_ = *weights;
  }

  void lower_bounds(std::span<double> out) const override { lower_bounds_part(out, 0, set_.size()); }

  bool lower_bounds_part(std::span<double> out, int begin, int end) const override {
    const int n = static_cast<int>(query_.rows());
    for (int b = begin; b < end; ++b) {
      const auto target = set_.model(b).features;
      const DtwBand cells = dtw_band(n, static_cast<int>(target.rows()), band_);
      auto& rows = rows_[static_cast<std::size_t>(b)];
      rows = dtw_row_bounds(query_, target, cells, weights_ptr());
      double sum = 0.0;
      for (double r : rows) sum += r;
      out[static_cast<std::size_t>(b)] = sum / static_cast<double>(n + target.rows());
    }
    return true;
  }

  double distance(int b, double abandon_above) const override {
    const auto target = set_.model(b).features;
    const DtwBand cells = dtw_band(static_cast<int>(query_.rows()), static_cast<int>(target.rows()), band_);
    const std::vector<double>* rows =
        rows_.size() == static_cast<std::size_t>(set_.size()) ? &rows_[static_cast<std::size_t>(b)] : nullptr;
    return dtw_warp(query_, target, cells, weights_ptr(), rows, abandon_above);
  }

 private:
  const Eigen::VectorXf* weights_ptr() const { return weights_.size() ? &weights_ : nullptr; }

  const ModelSet& set_;
  const FeatureMatrix& query_;
  double band_;
  Eigen::VectorXf weights_;
  // Row bounds per behaviour (sized in the constructor), filled by lower_bounds() or
  // lower_bounds_part() for disjoint ranges (called before any distance()) and only
  // read afterwards, so concurrent calls are safe.
  mutable std::vector<std::vector<double>> rows_;
};

class Dtw final : public Metric {
 public:
  explicit Dtw(const RetrievalSettings& settings) : alpha_(settings.alpha), band_(settings.dtw_band) {}
  std::string_view name() const override { return "dtw"; }
  double alpha() const override { return alpha_; }
  std::unique_ptr<PreparedQuery> prepare(const RetrievalModel& query, const ModelSet& set,
                                         const Eigen::VectorXf* weights) const override {
    return std::make_unique<DtwQuery>(query, set, weights, band_);
  }

 private:
  double alpha_;
  double band_;
};

}  // namespace

std::unique_ptr<Metric> make_dtw_metric(const RetrievalSettings& settings) {
  return std::make_unique<Dtw>(settings);
}

}  // namespace ps
