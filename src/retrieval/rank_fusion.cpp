// fuse-dtw-msm and fuse-dspm-msm: a pose measure (DTW, DSPM) and a movement measure
// (MSM) fused by their ranks, as the paper's discussion asks ("combine MSM and
// methods that consider pose similarities"). Reciprocal rank fusion: behaviour b
// scores s(b) = 1 / (k + r_pose(b)) + w / (k + r_move(b)), r the 1-based rank under
// each measure over the whole set, w the movement measure's weight
// (RetrievalSettings::fusion_move_weight); the distance is 1 - s(b) (k + 1) / (1 + w),
// in [0, 1), 0 for a behaviour both rank first. Ranks, unlike distances, need no common unit,
// and a behaviour that one measure misses (a reordered performance under DTW, a
// single moved limb under MSM) can still come up through the other.
//
// Each measure ranks its best 3k behaviours (with its own bounds); the others share
// the next rank. With a candidate stage (RankOptions::candidates), the pose measure
// ranks only the candidates and the movement measure still every behaviour. rank_groups does it over every skeleton group's query model at once
// (group_rank.cpp), so that the ranks are the whole set's; prepare() does it for one
// model (rank() on one query), the bounds then being the fused distances themselves.
// With Jvh, each measure's ranking is its own with Jvh (eq. 9-11), and the fused
// distance is not combined with Jvh a second time. 
#include <algorithm>
#include <span>
#include <vector>

#include "retrieval/metric.hpp"
#include "retrieval/rank.hpp"

namespace ps {
namespace {

// 1-based ranks under one measure of its best `depth` behaviours (rank(), so its
// bounds prune as for any query); every other behaviour shares rank depth + 1, which
// weighs at most 1 / (k + depth + 1) in the fused score.
std::vector<int> ranks_of(const Metric& metric, const RetrievalModel& query, const ModelSet& set,
                          const Eigen::VectorXf* weights, int depth, std::span<const int> candidates, int threads) {
  RankOptions options;
  options.top_n = depth;
  options.candidates = candidates;
  options.threads = threads;
  if (weights != nullptr) options.weights = *weights;
  std::vector<int> rank(static_cast<std::size_t>(set.size()), depth + 1);
  auto top = ps::rank(query, set, metric, options);
  if (!top) return rank;  // the query was checked by the caller's rank()
  for (std::size_t r = 0; r < top->size(); ++r) rank[static_cast<std::size_t>((*top)[r].index)] = static_cast<int>(r) + 1;
  return rank;
}

class FusedQuery final : public PreparedQuery {
 public:
  explicit FusedQuery(std::vector<double> distance) : distance_(std::move(distance)) {}
  void lower_bounds(std::span<double> out) const override { std::copy(distance_.begin(), distance_.end(), out.begin()); }
  bool lower_bounds_part(std::span<double> out, int begin, int end) const override {
    std::copy(distance_.begin() + begin, distance_.begin() + end, out.begin() + begin);
    return true;
  }
  double distance(int b, double) const override { return distance_[static_cast<std::size_t>(b)]; }

 private:
  std::vector<double> distance_;
};

class FusedMetric final : public Metric {
 public:
  FusedMetric(std::string_view name, std::unique_ptr<Metric> pose, std::unique_ptr<Metric> move,
              const RetrievalSettings& settings)
      : name_(name), pose_(std::move(pose)), move_(std::move(move)), k_(settings.fusion_k), alpha_(settings.msm_alpha) {
    parts_ = {pose_.get(), move_.get(), k_, settings.fusion_move_weight};
  }
  const FusedParts* fused() const override { return &parts_; }
  std::string_view name() const override { return name_; }
  double alpha() const override { return alpha_; }
  Status check(const ModelSet& set) const override {
    if (auto ok_pose = pose_->check(set); !ok_pose) return ok_pose;
    return move_->check(set);
  }
  std::unique_ptr<PreparedQuery> prepare(const RetrievalModel& query, const ModelSet& set,
                                         const Eigen::VectorXf* weights) const override {
    return prepare_among(query, set, weights, {}, 1);
  }
  // The candidates (when a candidate stage picked them) are the pose measure's: the
  // movement measure's bounds are cheap, and it ranks every behaviour.
  std::unique_ptr<PreparedQuery> prepare_among(const RetrievalModel& query, const ModelSet& set,
                                               const Eigen::VectorXf* weights, std::span<const int> candidates,
                                               int threads) const override {
    const int depth = 3 * k_;
    const auto pose_rank = ranks_of(*pose_, query, set, weights, depth, candidates, threads);
    const auto move_rank = ranks_of(*move_, query, set, weights, depth, {}, threads);
    std::vector<double> distance(static_cast<std::size_t>(set.size()));
    for (std::size_t b = 0; b < distance.size(); ++b) distance[b] = parts_.distance(pose_rank[b], move_rank[b]);
    return std::make_unique<FusedQuery>(std::move(distance));
  }

 private:
  std::string_view name_;
  std::unique_ptr<Metric> pose_, move_;
  int k_;
  double alpha_;
  FusedParts parts_;
};

}  // namespace

double FusedParts::distance(int pose_rank, int move_rank) const {
  const double s = 1.0 / (k + pose_rank) + move_weight / (k + move_rank);
  return std::max(0.0, 1.0 - s * (k + 1.0) / (1.0 + move_weight));
}

std::unique_ptr<Metric> make_fused_metric(std::string_view name, const RetrievalSettings& settings) {
  if (name == "fuse-dtw-msm") {
    return std::make_unique<FusedMetric>("fuse-dtw-msm", make_dtw_metric(settings), make_msm_metric(settings), settings);
  }
  if (name == "fuse-dspm-msm") {
    return std::make_unique<FusedMetric>("fuse-dspm-msm", make_dspm_pca_metric(settings), make_msm_metric(settings),
                                         settings);
  }
  return nullptr;
}

}  // namespace ps
