#include "retrieval/rank.hpp"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <cmath>
#include <limits>
#include <numeric>
#include <functional>

#include "core/worker_pool.hpp"

namespace ps {

double Match::probability() const { return std::exp(score); }

std::vector<double> jvh_similarities(const Eigen::VectorXf& query_histogram, const ModelSet& set,
                                     const Eigen::VectorXf* weights) {
  const int n = set.size();
  std::vector<double> out(static_cast<std::size_t>(n));
  const Eigen::VectorXd q = weights ? Eigen::VectorXd(query_histogram.cast<double>().cwiseProduct(weights->cast<double>()))
                                    : Eigen::VectorXd(query_histogram.cast<double>());
  const double total_q = q.sum();
  const Eigen::VectorXd w = weights ? Eigen::VectorXd(weights->cast<double>()) : Eigen::VectorXd::Ones(kFeatureDims);
  // sum_i sqrt(w_i h_qi * w_i h_bi) = sum_i w_i sqrt(h_qi) sqrt(h_bi): one product.
  // In float, as the set keeps the histograms (42-term sums: ~1e-7 relative).
  const Eigen::RowVectorXd numer =
      (Eigen::RowVectorXf(w.cwiseProduct(query_histogram.cast<double>().cwiseSqrt()).transpose().cast<float>()) *
       set.histogram_roots())
          .cast<double>();
  const Eigen::RowVectorXd totals =
      (Eigen::RowVectorXf(w.transpose().cast<float>()) * set.histograms()).cast<double>();
  for (int b = 0; b < n; ++b) {
    const double total_b = totals(b);
    double sim;
    if (total_q <= 0 && total_b <= 0) {
      sim = 1.0;
    } else if (total_q <= 0 || total_b <= 0) {
      sim = 0.0;
    } else {
      sim = std::clamp(numer(b) / std::sqrt(total_q * total_b), 0.0, 1.0);
    }
    out[static_cast<std::size_t>(b)] = sim;
  }
  return out;
}

namespace {

// Fewer behaviours than this per thread are not worth a thread.
constexpr int kMinPerThread = 64;

// Runs `work` on `threads` threads (this one included) and waits for all.
void run_on_threads(int threads, const std::function<void()>& work) { WorkerPool::shared().run(threads, work); }

bool better(const Match& a, const Match& b) {
  if (a.score != b.score) return a.score > b.score;
  return a.index < b.index;
}

}  // namespace

Expected<std::vector<Match>> rank(const RetrievalModel& query, const ModelSet& set,
                                  const Metric& metric, const RankOptions& options) {
  if (auto valid = check_model(query, "query"); !valid) return valid.take_error();
  if (query.pca.components() < 1) return make_error(ErrorKind::usage, "query has no PCA subspace");
  const Eigen::VectorXf* weights = nullptr;
  if (options.weights.size() != 0) {
    if (options.weights.size() != kFeatureDims || !options.weights.allFinite() ||
        options.weights.minCoeff() <= 0) {
      return make_error(ErrorKind::usage, "weights must be {} positive finite numbers", kFeatureDims);
    }
    weights = &options.weights;
  }
  if (options.threads < 1 || options.threads > 256) {
    return make_error(ErrorKind::usage, "threads must be in [1, 256], got {}", options.threads);
  }
  const int begin = options.begin, end = options.end < 0 ? set.size() : options.end;
  if (begin < 0 || begin > end || end > set.size()) {
    return make_error(ErrorKind::usage, "behaviour range [{}, {}) is not within the set's {}", begin, end,
                      set.size());
  }
  const int n = end - begin;  // how many are ranked
  const std::size_t top = options.top_n <= 0 ? static_cast<std::size_t>(n)
                                             : std::min<std::size_t>(static_cast<std::size_t>(options.top_n),
                                                                     static_cast<std::size_t>(n));
  std::vector<Match> best;
  if (n == 0 || top == 0) return best;

  if (auto usable = metric.check(set); !usable) return usable.take_error();
  const auto prepared = metric.prepare(query, set, weights);
  std::vector<double> bounds(static_cast<std::size_t>(set.size()));
  const int threads = std::min(options.threads, std::max(1, n / kMinPerThread));
  {
    // The bounds are most of a query's work: split them in parts between the threads
    // when the metric can (each part a run of behaviours, so each product stays batched).
    const int part = std::max(kMinPerThread, (n + 4 * threads - 1) / (4 * threads));
    if ((threads == 1 && n == set.size()) ||
        !prepared->lower_bounds_part(bounds, begin, std::min(begin + part, end))) {
      prepared->lower_bounds(bounds);
    } else {
      std::atomic<int> next{begin + part};
      run_on_threads(threads, [&] {
        for (int from = next.fetch_add(part); from < end; from = next.fetch_add(part)) {
          prepared->lower_bounds_part(bounds, from, std::min(from + part, end));
        }
      });
    }
  }
  std::vector<double> sims;
  if (options.jvh) sims = jvh_similarities(query.velocity_histogram, set, weights);
  const double alpha = metric.alpha();
  auto score_of = [&](int b, double distance) {
    return options.jvh ? -alpha * distance * distance + log_jvh_probability(sims[static_cast<std::size_t>(b)])
                       : -distance;
  };
  // Largest distance behaviour b may have and still score at least `threshold`.
  auto distance_limit = [&](int b, double threshold) {
    if (!options.jvh) return -threshold;
    const double room = log_jvh_probability(sims[static_cast<std::size_t>(b)]) - threshold;
    return room < -1e-12 ? -1.0 : room <= 0 ? 0.0 : std::sqrt(room / alpha);
  };
  // Most promising first: by the score the lower bound allows.
  std::vector<double> upper(static_cast<std::size_t>(set.size()));
  for (int b = begin; b < end; ++b) upper[static_cast<std::size_t>(b)] = score_of(b, bounds[static_cast<std::size_t>(b)]);
  // A heap rather than a sort: only the few behaviours that get evaluated are ever
  // taken off it, and building it is linear.
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), begin);
  auto less_promising = [&](int a, int b) {
    const double ua = upper[static_cast<std::size_t>(a)], ub = upper[static_cast<std::size_t>(b)];
    return ua != ub ? ua < ub : a > b;
  };
  std::make_heap(order.begin(), order.end(), less_promising);
  auto heap_end = order.end();

  constexpr double kInf = std::numeric_limits<double>::infinity();
  auto threshold = [&]() { return best.size() < top ? options.min_score : best.back().score; };
  auto insert = [&](const Match& match) {
    if (best.size() == top && !better(match, best.back())) return;
    best.insert(std::upper_bound(best.begin(), best.end(), match, better), match);
    if (best.size() > top) best.pop_back();
  };
  // Behaviours are evaluated in order of promise, each against the threshold known
  // when it starts (by several threads at once with threads > 1); once the next one's
  // bound cannot enter, none of the rest can. Abandoned or pruned behaviours surely
  // score below the final threshold, so the result does not depend on the timing.
  std::mutex lock;
  std::atomic<bool> finished{false};
  run_on_threads(threads, [&] {
    while (!finished.load(std::memory_order_relaxed)) {
      int b;
      double tau;
      {
        const std::lock_guard<std::mutex> guard(lock);
        if (heap_end == order.begin()) break;
        std::pop_heap(order.begin(), heap_end, less_promising);
        b = *--heap_end;
        tau = threshold();
      }
      if (upper[static_cast<std::size_t>(b)] < tau) {
        finished = true;
        break;
      }
      // Slightly widened, so a behaviour abandoned by the metric surely scores below tau.
      const double limit = tau == -kInf ? kInf : distance_limit(b, tau) * (1.0 + 1e-9) + 1e-12;
      const double distance = limit < 0 ? kInf : prepared->distance(b, limit);
      if (!std::isfinite(distance)) continue;
      if (score_of(b, distance) < options.min_score) continue;
      Match match;
      match.index = b;
      match.distance = distance;
      match.similarity = options.jvh ? sims[static_cast<std::size_t>(b)] : 0.0;
      match.score = score_of(b, distance);
      const std::lock_guard<std::mutex> guard(lock);
      insert(match);
    }
  });
  return best;
}

}  // namespace ps
