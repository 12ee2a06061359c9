// The probabilistic-PCA segmentation loop of segment.hpp on a frames x dims matrix.
//
// Cost: the model and test windows are kept as running sums of x and x x^T (each step
// moves `step` frames from the test window into the model and adds `step` new test
// frames), so a step costs 3 * step rank-1 updates, one D x D eigen-decomposition and
// r matrix-vector products. All buffers are allocated once per call.
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "segment/segment.hpp"

namespace ps {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Running sums of frames x and x x^T over a window of a centred data matrix.
struct WindowSums {
  Eigen::VectorXd sum;
  Eigen::MatrixXd outer;  // full square, symmetric

  explicit WindowSums(Eigen::Index dims) : sum(Eigen::VectorXd::Zero(dims)),
                                           outer(Eigen::MatrixXd::Zero(dims, dims)) {}
  void clear() {
    sum.setZero();
    outer.setZero();
  }
  // sign +1 adds frames [first, last), -1 removes them.
  void add(const RowMatrix& data, int first, int last, double sign) {
    const Eigen::Index dims = data.cols();
    for (int f = first; f < last; ++f) {
      const double* x = data.row(f).data();
      for (Eigen::Index j = 0; j < dims; ++j) {
        const double xj = sign * x[j];
        sum[j] += xj;
        double* column = outer.col(j).data();
        for (Eigen::Index i = 0; i < dims; ++i) column[i] += x[i] * xj;
      }
    }
  }
};

class Segmenter {
 public:
  Segmenter(const RowMatrix& data, const PpcaWindows& windows, std::vector<PpcaSample>* trace)
      : data_(data), w_(windows), trace_(trace), dims_(data.cols()), model_(dims_), test_(dims_),
        mean_(dims_), test_mean_(dims_), covariance_(dims_, dims_), product_(dims_),
        solver_(dims_) {}

  // The frame where the segment starting at `start` ends: the next cut, or the end.
  Expected<int> next_cut(int start) {
    const int frames = static_cast<int>(data_.rows());
    const int k0 = w_.model_frames;
    const int t = w_.test_frames;
    const int step = w_.step_frames;
    if (frames - start < k0 + t + 2 * step) return frames;  // too short for a peak
    model_.clear();
    test_.clear();
    model_.add(data_, start, start + k0, 1.0);
    test_.add(data_, start + k0, start + k0 + t, 1.0);
    // Rising: H has climbed out of the behaviour's model, by the ratio rule (above
    // rho times its lowest value since the segment began) or [BSP04]'s (some dH > R).
    bool rising = false;
    double previous = 0.0;
    double lowest = std::numeric_limits<double>::infinity();
    for (int k = k0;; k += step) {
      auto h = evaluate(start, k);
      if (!h) return h.take_error();
      if (k > k0) {
        const double dh = *h - previous;
        const bool climbing = w_.peak_ratio > 0.0 ? dh > 0.0 && *h > w_.peak_ratio * lowest
                                                  : dh > w_.peak_threshold;
        if (climbing) {
          rising = true;
        } else if (rising && dh < 0.0) {
          return start + k - step;  // H peaked at the previous step
        }
      }
      lowest = std::min(lowest, *h);
      previous = *h;
      const int next = start + k + step;  // first frame after the grown model
      if (next + t > frames) return frames;
      model_.add(data_, start + k, next, 1.0);
      test_.add(data_, start + k, next, -1.0);
      test_.add(data_, start + k + t, next + t, 1.0);
    }
  }

 private:
  // H for a model of frames [start, start + k) and test frames [start + k, start + k + T).
  Expected<double> evaluate(int start, int k) {
    const double n = k;
    mean_ = model_.sum / n;
    covariance_ = model_.outer / n;
    covariance_.noalias() -= mean_ * mean_.transpose();
    solver_.compute(covariance_, Eigen::ComputeEigenvectors);
    if (solver_.info() != Eigen::Success) {
      return make_error(ErrorKind::internal, "eigen-decomposition did not converge at frame {}",
                        start + k);
    }
    const auto& values = solver_.eigenvalues();  // ascending
    const Eigen::Index dims = dims_;
    double total = 0.0;
    for (Eigen::Index i = 0; i < dims; ++i) total += std::max(values[i], 0.0);
    // r: the fewest leading directions that keep the share of the variance.
    Eigen::Index kept = 0;
    double kept_sum = 0.0;
    while (kept < dims && (kept == 0 || kept_sum < w_.variance_kept * total)) {
      kept_sum += std::max(values[dims - 1 - kept], 0.0);
      ++kept;
    }
    const Eigen::Index discarded = dims - kept;
    double sigma2 = discarded > 0 ? std::max(total - kept_sum, 0.0) / static_cast<double>(discarded)
                                  : 0.0;
    sigma2 = std::max(sigma2, w_.min_variance);

    // Second moment of the test frames about the model's mean, S, through the sums:
    // v^T S v = v^T (outer / T) v - 2 (v.m)(v.mu) + (v.mu)^2, m the test mean.
    const double t = w_.test_frames;
    test_mean_ = test_.sum / t;
    const double trace_s = test_.outer.trace() / t - 2.0 * test_mean_.dot(mean_) + mean_.squaredNorm();
    double h = 0.0;
    double along_kept = 0.0;
    for (Eigen::Index i = 0; i < kept; ++i) {
      const auto v = solver_.eigenvectors().col(dims - 1 - i);
      product_.noalias() = test_.outer * v;
      const double vm = v.dot(test_mean_);
      const double vmu = v.dot(mean_);
      const double q = v.dot(product_) / t - 2.0 * vm * vmu + vmu * vmu;
      along_kept += q;
      h += q / std::max(values[dims - 1 - i], sigma2);
    }
    if (discarded > 0) h += std::max(trace_s - along_kept, 0.0) / sigma2;
    if (trace_ != nullptr) {
      trace_->push_back({start, k, static_cast<int>(kept), sigma2, h});
    }
    return h;
  }

  const RowMatrix& data_;
  const PpcaWindows& w_;
  std::vector<PpcaSample>* trace_;
  Eigen::Index dims_;
  WindowSums model_;
  WindowSums test_;
  Eigen::VectorXd mean_;
  Eigen::VectorXd test_mean_;
  Eigen::MatrixXd covariance_;
  Eigen::VectorXd product_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver_;
};

}  // namespace

Expected<std::vector<Segment>> segment_features(const Eigen::Ref<const SegmentInput>& data,
                                                const PpcaWindows& windows,
                                                std::vector<PpcaSample>* trace) {
  if (auto valid = windows.validate(); !valid) return valid.take_error();
  const auto frames = data.rows();
  if (frames > std::numeric_limits<int>::max() / 2) {
    return make_error(ErrorKind::usage, "{} frames are too many to segment", frames);
  }
  std::vector<Segment> segments;
  if (frames == 0) return segments;
  if (data.cols() == 0) return make_error(ErrorKind::usage, "cannot segment frames of no values");
  for (Eigen::Index f = 0; f < frames; ++f) {
    if (!data.row(f).allFinite()) {
      return make_error(ErrorKind::bad_input, "frame {} has a non-finite value", f);
    }
  }
  // Centred on the clip's mean, in double, so the running sums do not cancel.
  RowMatrix centred = data.cast<double>();
  centred.rowwise() -= centred.colwise().mean();

  Segmenter segmenter(centred, windows, trace);
  const int total = static_cast<int>(frames);
  for (int start = 0; start < total;) {
    auto end = segmenter.next_cut(start);
    if (!end) return end.take_error();
    segments.push_back({start, *end});
    start = *end;
  }
  return segments;
}

}  // namespace ps
