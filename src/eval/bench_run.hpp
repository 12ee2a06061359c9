// `bench`: the paper's Tables 3 and 4 on this machine. The median time of the whole
// query path (take file read, retargeted, features, model, ranked top 10) for every
// method, with and without Jvh, on 1 and 2 threads, beside the straightforward Eigen
// implementation of the same metric (retrieval/reference.hpp) timed in the same run.
// An index smaller than the wanted size is grown with perturbed copies of its
// behaviours (noise and body-size changes on the features), like the paper's large
// database of 3065 behaviours.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "app/query.hpp"
#include "eval/bench_open.hpp"
#include "retrieval/candidates.hpp"

namespace ps {

struct BenchSettings {
  int behaviors = 0;           // 0: the index as it is; else grown (or cut) to this many
  int queries = 15;            // timed queries per row (the median is reported)
  std::vector<int> threads = {1, 2};
  bool baseline = true;        // time the reference implementation too
  double baseline_budget_s = 3;  // per row: stop the reference after this long (at least 1 query)
  std::uint64_t seed = 1;
  std::vector<std::string> methods;  // metric names to time; empty: every one the index can answer
  // Also time every thread count again beside busy processes on the other cores
  // (BusyLoad), as the user's machine is when a build or a browser runs.
  bool loaded = false;
  // Also time start-up from a query file of the (grown) set: eval/bench_open.hpp.
  bool startup = false;
  // Also time each method with the candidate stage (retrieval/candidates.hpp) keeping
  // this many candidates (0: default_candidate_count), on the machine as it is, with
  // the recall of the exhaustive top 10.
  std::vector<int> candidate_counts;
  CandidateSettings candidate;
  RetrievalSettings retrieval;
};

struct BenchRow {
  std::string method;
  bool jvh = false;
  bool exact = false;  // DSPM over every frame
  int threads = 1;
  int behaviors = 0;
  int busy_processes = 0;     // spinning beside the queries (0: the machine as it was)
  double median_ms = 0;       // the whole path, take file to top 10
  double rank_median_ms = 0;  // of it, the ranking alone: from the query's model to the top 10
  std::optional<double> baseline_median_ms;  // single-threaded reference, whole path
  // The ranking's speed-up over the first thread count timed (usually 1): the median,
  // over the queries, of the ratio of the two times of the same query, timed back to
  // back. None for the first thread count's rows.
  std::optional<double> rank_speedup;
  int candidates = 0;  // kept by the candidate stage (0: every behaviour ranked)
  // With the candidate stage: the mean, over the queries, of the fraction of the
  // exhaustive ranking's top 10 that the staged ranking's top 10 holds.
  std::optional<double> recall;
  // ... and of the candidates the graph found, the fraction that are among the same
  // number nearest in the embedding found exhaustively (the graph's own recall).
  std::optional<double> graph_recall;
};

struct BenchReport {
  int behaviors = 0;
  double features_mb = 0;    // the behaviours' float32 features
  double model_set_mb = 0;   // what the ranking keeps in memory (features included)
  double median_take_ms = 0; // take file -> features, part of every row's time
  double median_model_ms = 0;       // the query's model (PCA, histogram), part of every row's time
  int skeleton_groups = 1;          // of the index as loaded
  double median_groups_take_ms = 0; // take file -> a query model per skeleton group, 1 thread
  double median_groups_take_ms_most = 0;  // the same on the most threads timed
  // A plain arithmetic loop's speed-up on the most threads timed, measured between the
  // queries: the ceiling for the rows' speed-ups at the time. None with one thread.
  std::optional<double> ceiling_speedup;
  int ceiling_pairs = 0;
  int most_threads = 1;  // of the thread counts timed
  std::vector<BenchRow> rows;
  std::vector<OpenRow> open_rows;  // with BenchSettings::startup
  // With candidate counts: building the candidate index of the (grown) set.
  std::optional<double> candidate_build_ms;
  int candidate_dims = 0;
  // ... written to a scratch folder and opened again (CandidateIndex::write, open),
  // cold (pages dropped) and cached, and the two files' size.
  double candidate_write_ms = 0, candidate_open_cold_ms = 0, candidate_open_cached_ms = 0, candidate_file_mb = 0;
  // With it, bench_command's whole loads of the index (open, behaviours, groups, set),
  // ms: from the rows, and from the query file (each with its files' pages dropped
  // from the page cache first).
  std::optional<double> load_rows_ms, load_file_ms;
  double load_rows_rss_mb = 0, load_file_rss_mb = 0;
  int load_behaviors = 0;  // VmRSS growth of each load
};

// Perturbed copies of the set's behaviours until it has `count` (the first
// min(count, size) are the originals); deterministic for a seed.
Expected<ModelSet> grow_model_set(const ModelSet& set, int count, std::uint64_t seed,
                                  const RetrievalSettings& settings);

// `takes`: take files to query with (cycled). `progress(done, total)` after each row.
Expected<BenchReport> run_bench(const LoadedIndex& index, const std::vector<std::filesystem::path>& takes,
                                const BenchSettings& settings,
                                const std::function<void(int, int)>& progress = {});

std::string bench_table(const BenchReport& report);  // beside the paper's figures
std::string bench_json(const BenchReport& report);

}  // namespace ps
