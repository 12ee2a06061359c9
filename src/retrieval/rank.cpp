#include "retrieval/rank.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <span>

#include "core/spin_lock.hpp"
#include "core/stable_split.hpp"
#include "core/worker_pool.hpp"

namespace ps {

double Match::probability() const { return std::exp(score); }

namespace {

// Eq. 8 as 1 - Sim = 1/2 sum_i (sqrt(p_i) - sqrt(r_i))^2 (the squared Hellinger
// distance), p and r the weighted histograms normalised to sum 1: a sum of small
// positive terms, so float gives it to a relative ~1e-6 where Sim itself, near 1,
// would lose that much of the score's Sim^2 - 1 to rounding. The query's side,
// prepared once: sqrt(p_i) and sqrt(w_i).
struct JvhQuery {
  using Bins = Eigen::Array<float, kFeatureDims, 1>;
  Bins root_p = Bins::Zero(), root_w = Bins::Ones(), w = Bins::Ones();
  double total = 0;  // sum_i w_i h_qi
};

JvhQuery prepare_jvh(const Eigen::VectorXf& query_histogram, const Eigen::VectorXf* weights) {
  JvhQuery q;
  for (int i = 0; i < kFeatureDims; ++i) {
    q.total += static_cast<double>(weights ? (*weights)(i) : 1.0f) * static_cast<double>(query_histogram(i));
  }
  for (int i = 0; i < kFeatureDims; ++i) {
    const double w = weights ? static_cast<double>((*weights)(i)) : 1.0;
    q.w(i) = static_cast<float>(w);
    q.root_w(i) = static_cast<float>(std::sqrt(w));
    if (q.total > 0) q.root_p(i) = static_cast<float>(std::sqrt(w * static_cast<double>(query_histogram(i)) / q.total));
  }
  return q;
}

// Eq. 8 for behaviours [begin, end) into out[begin, end). (Eigen's fixed-size sums are
// vectorised; a plain float loop would not be, as it may not reorder the additions.)
void jvh_similarities_part(const JvhQuery& q, const ModelSet& set, int begin, int end, std::span<double> out) {
  for (int b = begin; b < end; ++b) {
    const Eigen::Map<const JvhQuery::Bins> h(set.histograms().col(b).data());
    const Eigen::Map<const JvhQuery::Bins> root(set.histogram_roots().col(b).data());
    const float total_b = (q.w * h).sum();
    double sim;
    if (q.total <= 0 && total_b <= 0) {
      sim = 1.0;
    } else if (q.total <= 0 || total_b <= 0) {
      sim = 0.0;
    } else {
      const float deficit = (q.root_p - q.root_w * root * (1.0f / std::sqrt(total_b))).square().sum();  // 2 (1 - Sim)
      sim = std::clamp(1.0 - 0.5 * static_cast<double>(deficit), 0.0, 1.0);
    }
    out[static_cast<std::size_t>(b)] = sim;
  }
}

}  // namespace

std::vector<double> jvh_similarities(const Eigen::VectorXf& query_histogram, const ModelSet& set,
                                     const Eigen::VectorXf* weights) {
  std::vector<double> out(static_cast<std::size_t>(set.size()));
  jvh_similarities_part(prepare_jvh(query_histogram, weights), set, 0, set.size(), out);
  return out;
}

namespace {

// Fewer behaviours than this per thread are not worth a thread.
constexpr int kMinPerThread = 64;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Runs `work` on `threads` threads (this one included) and waits for all.
void run_on_threads(int threads, const std::function<void()>& work) { WorkerPool::shared().run(threads, work); }

bool better(const Match& a, const Match& b) { return ranks_before(a, b); }

// One query's ranking of behaviours [begin, end), in two phases: bound() computes
// every behaviour's lower bound (and Jvh similarity), hence the best score it could
// reach, and picks the `top` most promising; evaluate_all() evaluates those, which
// gives a threshold, then only the rest that can still pass it.
class Ranking {
 public:
  // `members`: the behaviours of [begin, end) to rank, ascending; empty: all of them.
  Ranking(const PreparedQuery& prepared, const ModelSet& set, const RankOptions& options, double alpha,
          const JvhQuery* jvh, int begin, int end, std::span<const int> members, std::size_t top)
      : prepared_(prepared), set_(set), options_(options), alpha_(alpha), jvh_(jvh), begin_(begin), end_(end),
        members_(members), count_(members.empty() ? end - begin : static_cast<int>(members.size())),
        top_(top), threads_(std::min(options.threads, std::max(1, count_ / kMinPerThread))),
        bounds_(static_cast<std::size_t>(set.size())), upper_(static_cast<std::size_t>(set.size())),
        sims_(jvh ? static_cast<std::size_t>(set.size()) : 0), tau_(options.min_score) {
    first_.reserve(2 * top);
  }

  void bound();
  std::vector<Match> evaluate_all();

 private:
  double sim(int b) const { return sims_[static_cast<std::size_t>(b)]; }
  double upper(int b) const { return upper_[static_cast<std::size_t>(b)]; }
  double score_of(int b, double distance) const {
    return jvh_ ? -alpha_ * distance * distance + log_jvh_probability(sim(b)) : -distance;
  }
  // Largest distance behaviour b may have and still score at least `threshold`.
  double distance_limit(int b, double threshold) const {
    if (!jvh_) return -threshold;
    const double room = log_jvh_probability(sim(b)) - threshold;
    return room < -1e-12 ? -1.0 : room <= 0 ? 0.0 : std::sqrt(room / alpha_);
  }
  bool more_promising(int a, int b) const {
    const double ua = upper(a), ub = upper(b);
    return ua != ub ? ua > ub : a < b;
  }
  auto promising_order() const {
    return [this](int a, int b) { return more_promising(a, b); };
  }
  void keep_most_promising(std::vector<int>& kept, int b) const;
  void finish_part(int from, int to, std::vector<int>& kept);
  void finish_member(int b, std::vector<int>& kept);
  void bound_members();
  void insert(const Match& match);
  bool evaluate(std::span<const int> list);

  const PreparedQuery& prepared_;
  const ModelSet& set_;
  const RankOptions& options_;
  const double alpha_;
  const JvhQuery* jvh_;  // null without Jvh
  const int begin_, end_;
  const std::span<const int> members_;
  const int count_;  // how many are ranked
  const std::size_t top_;
  const int threads_;
  std::vector<double> bounds_;
  std::vector<double> upper_;  // the best score each behaviour's lower bound allows
  std::vector<double> sims_;   // Jvh similarities, with Jvh only
  // The `top` most promising, gathered part by part: their scores give a first
  // threshold that leaves few behaviours to sort and evaluate (a sort or heap of every
  // behaviour costs more than their evaluations).
  std::vector<int> first_;
  SpinLock first_lock_;
  std::vector<Match> best_;
  SpinLock best_lock_;
  std::atomic<double> tau_;  // best_.back().score once best_ is full
};

// `kept` a heap of at most top_, the least promising at its front.
void Ranking::keep_most_promising(std::vector<int>& kept, int b) const {
  if (kept.size() == top_ && !more_promising(b, kept.front())) return;
  kept.push_back(b);
  std::push_heap(kept.begin(), kept.end(), promising_order());
  if (kept.size() > top_) {
    std::pop_heap(kept.begin(), kept.end(), promising_order());
    kept.pop_back();
  }
}

// A part's similarities and score bounds, its most promising kept in `kept`.
void Ranking::finish_part(int from, int to, std::vector<int>& kept) {
  if (jvh_) jvh_similarities_part(*jvh_, set_, from, to, sims_);
  for (int b = from; b < to; ++b) {
    upper_[static_cast<std::size_t>(b)] = score_of(b, bounds_[static_cast<std::size_t>(b)]);
    keep_most_promising(kept, b);
  }
}

void Ranking::finish_member(int b, std::vector<int>& kept) {
  if (jvh_) jvh_similarities_part(*jvh_, set_, b, b + 1, sims_);
  upper_[static_cast<std::size_t>(b)] = score_of(b, bounds_[static_cast<std::size_t>(b)]);
  keep_most_promising(kept, b);
}

// The bounds of the members alone: each run of members within one lane block is one
// part (the block's bounds come together), the runs shared between the threads.
void Ranking::bound_members() {
  if (!prepared_.lower_bounds_part(bounds_, begin_, begin_)) {  // the metric bounds all or none
    prepared_.lower_bounds(bounds_);
    for (const int b : members_) finish_member(b, first_);
    return;
  }
  constexpr int kLanes = ModelSet::kLanes;
  std::vector<std::size_t> run_starts;  // into members_
  for (std::size_t i = 0; i < members_.size(); ++i) {
    if (i == 0 || members_[i] / kLanes != members_[i - 1] / kLanes) run_starts.push_back(i);
  }
  run_starts.push_back(members_.size());
  const std::size_t runs = run_starts.size() - 1;
  constexpr std::size_t kRunsPerPart = 16;
  std::atomic<std::size_t> next{0};
  run_on_threads(threads_, [&] {
    std::vector<int> kept;
    kept.reserve(top_ + 1);
    for (std::size_t part = next.fetch_add(kRunsPerPart); part < runs; part = next.fetch_add(kRunsPerPart)) {
      for (std::size_t r = part; r < std::min(runs, part + kRunsPerPart); ++r) {
        const int from = members_[run_starts[r]], to = members_[run_starts[r + 1] - 1] + 1;
        prepared_.lower_bounds_part(bounds_, from, to);
        for (std::size_t i = run_starts[r]; i < run_starts[r + 1]; ++i) finish_member(members_[i], kept);
      }
    }
    const std::lock_guard<SpinLock> guard(first_lock_);
    for (const int b : kept) keep_most_promising(first_, b);
  });
}

void Ranking::bound() {
  if (!members_.empty()) {
    bound_members();
    return;
  }
  // The bounds are most of a query's work: split them in parts between the threads
  // when the metric can (each part a run of behaviours, so each product stays batched;
  // whole lane blocks, so none is computed twice), each thread the same parts from one
  // query to the next (StableSplit). Small parts, so that a thread that starts late or
  // runs slower gives the rest of its share away. An empty part asks whether the
  // metric can.
  const int n = end_ - begin_;
  constexpr int kLanes = ModelSet::kLanes;
  const int part =
      (std::max(kMinPerThread, (n + 16 * threads_ - 1) / (16 * threads_)) + kLanes - 1) / kLanes * kLanes;
  if ((threads_ == 1 && n == set_.size()) || !prepared_.lower_bounds_part(bounds_, begin_, begin_)) {
    prepared_.lower_bounds(bounds_);
    finish_part(begin_, end_, first_);
    return;
  }
  StableSplit parts((n + part - 1) / part, threads_);
  run_on_threads(threads_, [&] {
    std::vector<int> kept;  // one heap per thread over all its parts, merged once at its end
    kept.reserve(top_ + 1);
    const int slot = WorkerPool::slot();
    for (int p = parts.next(slot); p >= 0; p = parts.next(slot)) {
      const int from = begin_ + p * part, to = std::min(from + part, end_);
      prepared_.lower_bounds_part(bounds_, from, to);
      finish_part(from, to, kept);
    }
    const std::lock_guard<SpinLock> guard(first_lock_);
    for (const int b : kept) keep_most_promising(first_, b);
  });
}

void Ranking::insert(const Match& match) {
  const std::lock_guard<SpinLock> guard(best_lock_);
  if (best_.size() == top_ && !better(match, best_.back())) return;
  best_.insert(std::upper_bound(best_.begin(), best_.end(), match, better), match);
  if (best_.size() > top_) best_.pop_back();
  if (best_.size() == top_) tau_.store(std::max(options_.min_score, best_.back().score));
}

// Evaluates `list` (most promising first) on the threads, each behaviour against the
// threshold known when it starts; once one's bound cannot enter, none of the rest can.
// Abandoned or pruned behaviours surely score below the final threshold, so the result
// does not depend on the timing. True once a bound could not enter.
bool Ranking::evaluate(std::span<const int> list) {
  if (list.empty()) return false;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> finished{false};
  run_on_threads(std::min<int>(threads_, static_cast<int>(list.size())), [&] {
    for (std::size_t i = next.fetch_add(1); i < list.size() && !finished.load(std::memory_order_relaxed);
         i = next.fetch_add(1)) {
      const int b = list[i];
      const double threshold = tau_.load();
      if (upper(b) < threshold) {
        finished = true;
        break;
      }
      // Slightly widened, so a behaviour abandoned by the metric surely scores below tau.
      const double limit = threshold == -kInf ? kInf : distance_limit(b, threshold) * (1.0 + 1e-9) + 1e-12;
      const double distance = limit < 0 ? kInf : prepared_.distance(b, limit);
      if (!std::isfinite(distance)) continue;
      const double score = score_of(b, distance);
      if (score < options_.min_score) continue;
      Match match;
      match.index = b;
      match.distance = distance;
      match.similarity = jvh_ ? sim(b) : 0.0;
      match.score = score;
      insert(match);
    }
  });
  return finished.load();
}

std::vector<Match> Ranking::evaluate_all() {
  std::sort(first_.begin(), first_.end(), promising_order());
  const bool done_within_first = evaluate(first_);
  const int last_first = first_.back();
  // The rest are less promising than the last of the first: none can enter unless it can.
  if (done_within_first || first_.size() >= static_cast<std::size_t>(count_) ||
      upper(last_first) < tau_.load()) {
    return std::move(best_);
  }
  // Those that still could, most promising first.
  const double threshold = tau_.load();
  std::vector<int> rest;
  auto consider = [&](int b) {
    if (upper(b) >= threshold && more_promising(last_first, b)) rest.push_back(b);
  };
  if (members_.empty()) {
    for (int b = begin_; b < end_; ++b) consider(b);
  } else {
    for (const int b : members_) consider(b);
  }
  // In growing chunks, each picked and sorted only when reached: DSPM's looser bounds
  // can leave thousands, of which a few dozen are evaluated.
  std::size_t done = 0;
  while (done < rest.size()) {
    const std::size_t chunk = std::min(rest.size() - done, std::max<std::size_t>(32, done));
    const auto from = rest.begin() + static_cast<std::ptrdiff_t>(done);
    const auto to = from + static_cast<std::ptrdiff_t>(chunk);
    if (to != rest.end()) std::nth_element(from, to, rest.end(), promising_order());
    std::sort(from, to, promising_order());
    if (evaluate(std::span<const int>(&*from, chunk))) break;
    done += chunk;
    const double now = tau_.load();  // drop what can no longer enter
    rest.erase(std::remove_if(rest.begin() + static_cast<std::ptrdiff_t>(done), rest.end(),
                              [&](int b) { return upper(b) < now; }),
               rest.end());
  }
  return std::move(best_);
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
  // The candidates within [begin, end), when a candidate stage picked them.
  std::span<const int> members;
  if (!options.candidates.empty()) {
    for (std::size_t i = 0; i < options.candidates.size(); ++i) {
      const int c = options.candidates[i];
      if (c < 0 || c >= set.size() || (i > 0 && c <= options.candidates[i - 1])) {
        return make_error(ErrorKind::usage, "candidate {} (at {}) is out of order or not within the set's {}", c, i,
                          set.size());
      }
    }
    const auto first = std::lower_bound(options.candidates.begin(), options.candidates.end(), begin);
    const auto last = std::lower_bound(first, options.candidates.end(), end);
    members = std::span<const int>(first, last);
    if (members.empty() && metric.fused() == nullptr) return std::vector<Match>{};
  }
  // A fused metric ranks its parts while preparing (its pose measure among the
  // candidates), then every behaviour by the fused ranks: what its movement measure
  // finds outside the candidates stays.
  const std::span<const int> ranked = metric.fused() != nullptr ? std::span<const int>{} : members;
  const int n = ranked.empty() ? end - begin : static_cast<int>(ranked.size());  // how many are ranked
  const std::size_t top = options.top_n <= 0 ? static_cast<std::size_t>(n)
                                             : std::min<std::size_t>(static_cast<std::size_t>(options.top_n),
                                                                     static_cast<std::size_t>(n));
  if (n == 0 || top == 0) return std::vector<Match>{};

  if (auto usable = metric.check(set); !usable) return usable.take_error();
  const auto prepared = metric.prepare_among(query, set, weights, members, options.threads);
  const JvhQuery jvh = options.jvh ? prepare_jvh(query.velocity_histogram, weights) : JvhQuery{};
  Ranking ranking(*prepared, set, options, metric.alpha(), options.jvh ? &jvh : nullptr, begin, end, ranked, top);
  ranking.bound();
  return ranking.evaluate_all();
}

bool ranks_before(const Match& a, const Match& b) {
  if (a.score != b.score) return a.score > b.score;
  return a.index < b.index;
}

}  // namespace ps
