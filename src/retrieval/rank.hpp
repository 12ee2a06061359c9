// Ranking a ModelSet against a query with one metric, optionally combined with the
// joint velocity histogram (paper section 5, eq. 9-11).
//
// Combination: p = p_metric * p_jvh with p_metric = exp(-alpha * D^2) (eq. 9) and
// p_jvh = exp(-(1 - Sim^2)) = exp(Sim^2 - 1), Sim the Bhattacharyya coefficient of
// eq. 8. Eq. 10 is printed as exp(1 - Sim^2), which grows as the histograms become
// *less* similar (Sim = 0 scores e, Sim = 1 scores 1), contradicting the text
// ("assumed a Gaussian probability distribution", adding Jvh "improved the results");
// a minus sign has evidently been lost. exp(-(1 - Sim^2)) is that one-sign correction:
// it is 1 for identical histograms, 1/e for disjoint ones, the same span [1/e, 1] that
// alpha = 0.01 gives p_DSPM over the paper's D range [0, 10] (settings.hpp), which is
// why alpha was chosen so. (exp(-(1 - Sim)), a Gaussian in the Hellinger distance,
// would be the other plausible reading; it ranks the same way on Sim alone.)
//
// Scores: Match::score is log p = -alpha D^2 + Sim^2 - 1 with Jvh, -D without; higher
// is better either way. Ties are broken by the lower index, so rankings are
// deterministic. Only behaviours whose lower bound could still enter the top N are
// evaluated exactly; the result is the same as evaluating all of them.
#pragma once

#include <limits>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"
#include "retrieval/metric.hpp"
#include "retrieval/model.hpp"

namespace ps {

struct RankOptions {
  int top_n = 10;           // <= 0: every behaviour
  bool jvh = false;         // combine with the joint velocity histogram (eq. 9-11)
  Eigen::VectorXf weights;  // empty, or 42 positive per-dimension weights (weights.hpp)
  int threads = 1;          // for the exact evaluations
  // Rank only behaviours [begin, end) of the set (end < 0: to the last); Match::index
  // stays an index into the whole set.
  int begin = 0, end = -1;
  // Behaviours scoring below this are left out (and pruned early): the score another
  // ranking's N-th best already reached, when rankings of parts are merged.
  double min_score = -std::numeric_limits<double>::infinity();
  // Non-empty: rank only these behaviours (ascending, distinct, within the set; those
  // outside [begin, end) are ignored), as a candidate stage picked them
  // (candidates.hpp). Rank fusion ranks its pose measure among them and its movement
  // measure over every behaviour (rank_fusion.cpp). The span must outlive the call.
  std::span<const int> candidates;
};

struct Match {
  int index = 0;          // into the ModelSet
  double distance = 0;    // the metric's D (lower is better)
  double similarity = 0;  // Sim of eq. 8 (weighted bins when weighted), with jvh only
  double score = 0;       // higher is better: -D, or log(p_metric * p_jvh) with jvh
  double probability() const;  // exp(score) with jvh
};

// The ranking's order: higher score first, ties by the lower index.
bool ranks_before(const Match& a, const Match& b);

// Best first. Usage errors for a malformed query, weights or options.
Expected<std::vector<Match>> rank(const RetrievalModel& query, const ModelSet& set,
                                  const Metric& metric, const RankOptions& options = {});

// Eq. 8 between the query's histogram and every behaviour's, with the bins scaled by
// `weights` when given (null: exactly histogram_similarity).
std::vector<double> jvh_similarities(const Eigen::VectorXf& query_histogram, const ModelSet& set,
                                     const Eigen::VectorXf* weights);

// log p_jvh (eq. 10 as corrected above).
inline double log_jvh_probability(double similarity) { return similarity * similarity - 1.0; }

}  // namespace ps
