#include "eval/bench_run.hpp"

#include "eval/busy_load.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <iterator>
#include <numeric>
#include <optional>

#include <fmt/format.h>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/worker_pool.hpp"
#include "eval/measure.hpp"
#include "puppet/take_file.hpp"
#include "retrieval/metric.hpp"
#include "retrieval/reference.hpp"
#include "core/json_text.hpp"

namespace ps {
namespace {

using Clock = std::chrono::steady_clock;

double model_bytes(const ModelSet& set) {
  // Every array the set keeps (the behaviours' features, means and histograms among them).
  const ModelSetArrays a = set.arrays();
  const std::size_t floats = a.bases.size() + a.means.size() + a.histograms.size() + a.roots.size() +
                             a.lane_bases.size() + a.lane_probes.size() + a.sampled.size() + a.features.size();
  return static_cast<double>(floats) * 4 +
         static_cast<double>(a.sample_offsets.size() + a.ranks.size()) * 4 +
         static_cast<double>(a.feature_offsets.size()) * 8;
}

// The paper's times per query, seconds: Table 3 (Matlab, small database) and Table 4
// (C++ on a Core2 Duo, 3065 behaviours).
std::string paper_figures(const BenchRow& row) {
  if (row.exact) return "";
  const std::string key = row.method + (row.jvh ? "+jvh" : "");
  if (key == "dtw") return "Table 3: 57.1 s";
  if (key == "sm-pca") return "Table 3: 8.6 s";
  if (key == "msm") return "Table 3: 0.2 s; Table 4: 2.3 ms";
  if (key == "msm+jvh") return "Table 4: 9.3 ms";
  if (key == "dspm-pca") return "Table 3: 2.9 s; Table 4: 540 ms";
  if (key == "dspm-pca+jvh") return "Table 4: 760 ms";
  if (key == "sm-gplvm") return "Table 3: 189.7 s";
  if (key == "dspm-gplvm") return "Table 3: 157.7 s";
  return "";
}

// What more threads can gain at all on this machine at the moment: plain arithmetic in
// registers, no memory traffic, split into parts taken by the pool's threads as the
// ranking's bounds are, about as long as a subspace query's ranking on one thread
// (the two cores of these machines do not always run at the same speed, nor alone).
double arithmetic_ms(int threads) {
  constexpr int kParts = 32, kSteps = 3000;
  using Chains = Eigen::Array<float, 32, 1>;  // independent multiply-add chains
  std::array<float, kParts> sums{};
  std::atomic<int> next{0};
  const auto start = Clock::now();
  WorkerPool::shared().run(threads, [&] {
    for (int part = next.fetch_add(1); part < kParts; part = next.fetch_add(1)) {
      Chains a = Chains::LinSpaced(static_cast<float>(part), static_cast<float>(part) + 1.0f);
      for (int step = 0; step < kSteps; ++step) a = a * 0.999999f + 1e-7f;
      sums[static_cast<std::size_t>(part)] = a.sum();
    }
  });
  const double ms = ms_since(start);
  volatile float sink = 0;  // keeps the work
  for (const float v : sums) sink = sink + v;
  return ms;
}

// Writes the candidate index to a scratch folder and opens it cold and cached.
Status time_candidate_files(const CandidateIndex& stage, BenchReport& report) {
  const auto file = std::filesystem::temp_directory_path() / fmt::format("bench-{}.candidates", ::getpid());
  const auto graph = std::filesystem::path(file.string() + ".graph");
  const std::string key = "bench";
  auto start = Clock::now();
  Status status = stage.write(file, key);
  report.candidate_write_ms = ms_since(start);
  for (const bool cold : {true, false}) {
    if (!status) break;
    if (cold) {
      static_cast<void>(drop_cached_pages(file));
      static_cast<void>(drop_cached_pages(graph));
    }
    start = Clock::now();
    auto opened = CandidateIndex::open(file, key, stage.size());
    (cold ? report.candidate_open_cold_ms : report.candidate_open_cached_ms) = ms_since(start);
    if (!opened) status = opened.take_error();
  }
  std::error_code ec;
  report.candidate_file_mb =
      static_cast<double>(std::filesystem::file_size(file, ec) + std::filesystem::file_size(graph, ec)) / 1e6;
  std::filesystem::remove(file, ec);
  std::filesystem::remove(graph, ec);
  return status;
}

}  // namespace

Expected<ModelSet> grow_model_set(const ModelSet& set, int count, std::uint64_t seed,
                                  const RetrievalSettings& settings) {
  if (count < 1) return make_error(ErrorKind::usage, "the benchmark needs at least 1 behaviour, got {}", count);
  std::vector<RetrievalModel> models;
  models.reserve(static_cast<std::size_t>(count));
  SeededRandom random(seed);
  for (int i = 0; i < count; ++i) {
    const ModelView source = set.model(i % set.size());
    if (i < set.size()) {
      models.push_back(set.as_query(i));
      continue;
    }
    // Another performer: body size within 10%, 1 cm of noise per coordinate.
    FeatureMatrix features = source.features;
    const float scale = static_cast<float>(0.9 + 0.2 * random.uniform());
    for (Eigen::Index k = 0; k < features.size(); ++k) {
      features.data()[k] = features.data()[k] * scale + static_cast<float>(0.02 * (random.uniform() - 0.5));
    }
    models.push_back(make_model(std::move(features), settings.subspace_dims));  // no more than the set keeps
  }
  return ModelSet::build(std::move(models), settings);
}

Expected<BenchReport> run_bench(const LoadedIndex& index, const std::vector<std::filesystem::path>& takes,
                                const BenchSettings& settings, const std::function<void(int, int)>& progress) {
  if (takes.empty()) return make_error(ErrorKind::usage, "the benchmark needs at least one take");
  if (settings.queries < 1) return make_error(ErrorKind::usage, "queries must be at least 1");
  if (settings.threads.empty()) return make_error(ErrorKind::usage, "no thread count to time");
  for (int t : settings.threads) {
    if (t < 1 || t > 256) return make_error(ErrorKind::usage, "threads must be in [1, 256], got {}", t);
  }
  // The index, grown to the wanted size when asked.
  const ModelSet* set = index.set.get();
  std::optional<ModelSet> grown;
  if (settings.behaviors > 0 && settings.behaviors != set->size()) {
    auto made = grow_model_set(*set, settings.behaviors, settings.seed, settings.retrieval);
    if (!made) return made.take_error();
    grown = std::move(*made);
    set = &*grown;
  }
  BenchReport report;
  report.behaviors = set->size();
  double feature_floats = 0;
  for (int b = 0; b < set->size(); ++b) feature_floats += static_cast<double>(set->model(b).features.size());
  report.features_mb = feature_floats * 4 / 1e6;
  report.model_set_mb = model_bytes(*set) / 1e6;

  // Take to features, then the model from those features, once per take (both are part
  // of every row's time); a take that cannot be queried fails here, before any row.
  std::vector<double> take_ms, model_ms;
  for (const auto& take : takes) {
    auto start = Clock::now();
    auto features = take_features(index, take);
    if (!features) return features.take_error();
    take_ms.push_back(ms_since(start));
    start = Clock::now();
    const RetrievalModel model = make_model(std::move(*features));
    model_ms.push_back(ms_since(start));
  }
  report.median_take_ms = median(take_ms);
  report.median_model_ms = median(model_ms);
  // A real query retargets the take onto every skeleton group of the index (the grown
  // copies below keep no skeletons, so the rows use the query skeleton's alone): the
  // cost of that step over the index as loaded, file read included.
  report.skeleton_groups = std::max<int>(1, static_cast<int>(index.groups.size()));
  const int most_threads = *std::max_element(settings.threads.begin(), settings.threads.end());
  report.most_threads = most_threads;
  std::vector<int> group_threads = {1};
  if (most_threads > 1) group_threads.push_back(most_threads);
  for (const int threads : group_threads) {
    std::vector<double> group_ms;
    for (int repeat = 0; repeat < 3; ++repeat) {
      for (const auto& take : takes) {
        const auto start = Clock::now();
        WorkerPool::shared().expect(threads);
        auto read = read_take(take);
        if (!read) return read.take_error();
        auto models = take_models(index, *read, false, threads);
        if (!models) return models.take_error();
        group_ms.push_back(ms_since(start));
      }
    }
    (threads == 1 ? report.median_groups_take_ms : report.median_groups_take_ms_most) = median(group_ms);
  }
  // One query over the whole path, the take file read, retargeted and modelled each
  // time, ranked by `ranker`; its time in ms.
  // Also the ranking's own time (from the query's model to its top 10), which is what
  // the metric itself costs.
  struct QueryTime {
    double total_ms, rank_ms;
  };
  auto timed_query = [&](int q, const auto& ranker, int threads) -> Expected<QueryTime> {
    const auto start = Clock::now();
    WorkerPool::shared().expect(threads);  // as rank_groups does (retrieval/group_rank.hpp)
    auto features = take_features(index, takes[static_cast<std::size_t>(q) % takes.size()]);
    if (!features) return features.take_error();
    const RetrievalModel model = make_model(std::move(*features));
    const auto ranking_start = Clock::now();
    if (auto ranked = ranker(model); !ranked) return ranked.take_error();
    return QueryTime{ms_since(start), ms_since(ranking_start)};
  };

  struct Config {
    std::string method;
    bool jvh, exact;
  };
  for (const auto& name : settings.methods) {  // a named method must exist and be answerable
    auto metric = make_metric(name, settings.retrieval);
    if (!metric) return metric.take_error();
    if (auto usable = (*metric)->check(*set); !usable) return usable.take_error();
  }
  auto chosen = [&](std::string_view name) {
    return settings.methods.empty() ||
           std::find(settings.methods.begin(), settings.methods.end(), name) != settings.methods.end();
  };
  std::vector<Config> configs;
  for (const auto name : metric_names()) {
    if (!chosen(name)) continue;
    auto available = make_metric(name, settings.retrieval);
    if (!available || !(*available)->check(*set)) continue;  // e.g. no GP-LVM models
    for (const bool jvh : {false, true}) configs.push_back({std::string(name), jvh, false});
  }
  if (chosen("dspm-pca")) {
    configs.push_back({"dspm-pca", false, true});
    configs.push_back({"dspm-pca", true, true});
  }

  int done = 0;
  const int total = static_cast<int>(configs.size());
  std::shared_ptr<const CandidateIndex> stage;
  if (!settings.candidate_counts.empty()) {
    const auto start = Clock::now();
    auto built = CandidateIndex::build(*set, settings.candidate);
    if (!built) return built.take_error();
    report.candidate_build_ms = ms_since(start);
    report.candidate_dims = (*built)->dims();
    stage = std::move(*built);
    if (auto files = time_candidate_files(*stage, report); !files) return files.take_error();
  }
  std::vector<double> ceiling;  // paired ratios of the plain arithmetic loop
  for (const auto& config : configs) {
    RetrievalSettings retrieval = settings.retrieval;
    retrieval.exact = config.exact;
    auto metric = make_metric(config.method, retrieval);
    if (!metric) return metric.take_error();
    std::optional<double> baseline;
    // The plain implementations cover the PCA metrics and DTW (retrieval/reference.hpp),
    // not the GP-LVM ones nor rank fusion.
    const bool has_reference =
        config.method.find("gplvm") == std::string::npos && config.method.rfind("fuse-", 0) == std::string::npos;
    if (settings.baseline && has_reference) {
      std::vector<double> times;
      const auto budget_start = Clock::now();
      RankOptions options;
      options.jvh = config.jvh;
      for (int q = 0; q < settings.queries; ++q) {
        auto ms = timed_query(q, [&](const RetrievalModel& model) {
          return reference_rank(config.method, model, *set, retrieval, options);
        }, 1);
        if (!ms) return ms.take_error();
        times.push_back(ms->total_ms);
        if (ms_since(budget_start) > settings.baseline_budget_s * 1000) break;
      }
      baseline = median(times);
    }
    // Every thread count on the same query back to back, in an order that rotates, so
    // that the machine's slower moments fall on them alike; the speed-up is the median of
    // the paired ratios. A ceiling pair follows each query's (see arithmetic_ms).
    // With `candidates` > 0, each query ranks only what the candidate stage keeps (its
    // search timed as part of the ranking), and its top 10 is checked against the
    // exhaustive one's.
    // Each query's exhaustive top 10, ranked once for every candidate count (untimed).
    std::vector<std::optional<std::vector<int>>> exhaustive_tops(static_cast<std::size_t>(settings.queries));
    auto time_rows = [&](int busy_processes, int candidates) -> Status {
      const std::size_t counts = settings.threads.size();
      std::vector<std::vector<double>> times(counts), rank_times(counts);
      std::vector<double> recalls, graph_recalls;
      for (int q = 0; q < settings.queries; ++q) {
        if (candidates > 0) {
          auto features = take_features(index, takes[static_cast<std::size_t>(q) % takes.size()]);
          if (!features) return features.take_error();
          const RetrievalModel model = make_model(std::move(*features));
          auto& exhaustive = exhaustive_tops[static_cast<std::size_t>(q)];
          if (!exhaustive) {
            RankOptions options;
            options.jvh = config.jvh;
            auto top = rank(model, *set, **metric, options);
            if (!top) return top.take_error();
            exhaustive.emplace();
            for (const Match& m : *top) exhaustive->push_back(m.index);
          }
          const std::vector<int> found = stage->nearest(model, candidates);
          const std::vector<int> truth = stage->nearest_exhaustive(*set, model, candidates);
          std::vector<int> both;
          std::set_intersection(found.begin(), found.end(), truth.begin(), truth.end(), std::back_inserter(both));
          graph_recalls.push_back(truth.empty() ? 1.0 : static_cast<double>(both.size()) / static_cast<double>(truth.size()));
        }
        for (std::size_t i = 0; i < counts; ++i) {
          const std::size_t c = (i + static_cast<std::size_t>(q)) % counts;
          RankOptions options;
          options.jvh = config.jvh;
          options.threads = settings.threads[c];
          options.top_n = 10;
          std::vector<Match> staged_top;
          auto ranker = [&](const RetrievalModel& model) -> Expected<std::vector<Match>> {
            if (candidates == 0) return rank(model, *set, **metric, options);
            const std::vector<int> kept = stage->nearest(model, candidates);
            RankOptions among = options;
            among.candidates = kept;
            auto top = rank(model, *set, **metric, among);
            if (top) staged_top = *top;
            return top;
          };
          // The next take untimed first, so that the query finds the caches as a run of
          // queries on this thread count leaves them, not as the other count's did (nor
          // holding its own candidates: a warm-up on the same query gave two-thread DSPM
          // 1.84x in BM_RankTwoThreads, against 1.57 to 1.62x with the next one).
          if (auto warm = timed_query(q + 1, ranker, options.threads); !warm) return warm.take_error();
          auto ms = timed_query(q, ranker, options.threads);
          if (!ms) return ms.take_error();
          times[c].push_back(ms->total_ms);
          rank_times[c].push_back(ms->rank_ms);
          if (candidates > 0 && i == 0) {
            const std::vector<int>& exhaustive = *exhaustive_tops[static_cast<std::size_t>(q)];
            int found = 0;
            for (const Match& m : staged_top) found += std::count(exhaustive.begin(), exhaustive.end(), m.index) > 0;
            recalls.push_back(exhaustive.empty() ? 1.0 : static_cast<double>(found) / static_cast<double>(exhaustive.size()));
          }
        }
        if (most_threads > 1 && busy_processes == 0 && candidates == 0) {
          WorkerPool::shared().expect(most_threads);
          const double one = arithmetic_ms(1), many = arithmetic_ms(most_threads);
          ceiling.push_back(one / many);
        }
      }
      for (std::size_t c = 0; c < counts; ++c) {
        std::optional<double> speedup;
        if (c > 0) {
          std::vector<double> ratios;
          for (std::size_t q = 0; q < rank_times[c].size(); ++q) ratios.push_back(rank_times[0][q] / rank_times[c][q]);
          speedup = median(ratios);
        }
        BenchRow row{config.method, config.jvh, config.exact, settings.threads[c], set->size(),
                     busy_processes, median(times[c]), median(rank_times[c]), candidates ? std::nullopt : baseline,
                     speedup, candidates, std::nullopt, std::nullopt};
        if (candidates > 0) {
          const auto mean = [](const std::vector<double>& v) {
            return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
          };
          row.recall = mean(recalls);
          row.graph_recall = mean(graph_recalls);
        }
        report.rows.push_back(row);
      }
      return ok();
    };
    if (auto status = time_rows(0, 0); !status) return status.take_error();
    for (const int count : settings.candidate_counts) {
      if (config.exact) break;
      const int kept = count > 0 ? count : default_candidate_count(set->size());
      if (auto status = time_rows(0, kept); !status) return status.take_error();
    }
    if (settings.loaded) {
      // Bounded in time whatever happens: the rows of one method take well under this.
      auto load = BusyLoad::start(120.0);
      if (!load) return load.take_error();
      if (load->processes() > 0) {
        auto status = time_rows(load->processes(), 0);
        load->stop();
        if (!status) return status.take_error();
      }
    }
    if (progress) progress(++done, total);
  }
  if (settings.startup) {
    auto open_rows = time_open(index, *set, takes, settings.methods, settings.retrieval,
                               std::filesystem::temp_directory_path());
    if (!open_rows) return open_rows.take_error();
    report.open_rows = std::move(*open_rows);
  }
  if (!ceiling.empty()) {
    report.ceiling_speedup = median(ceiling);
    report.ceiling_pairs = static_cast<int>(ceiling.size());
  }
  return report;
}

std::string bench_table(const BenchReport& report) {
  std::string out = fmt::format(
      "{} behaviours: features {:.1f} MB (float32), ranking data {:.1f} MB ({:.2f}x); of every query, take file "
      "to features {:.2f} ms and the query's model (PCA, histogram) {:.2f} ms\n\n",
      report.behaviors, report.features_mb, report.model_set_mb, report.model_set_mb / std::max(report.features_mb, 1e-9),
      report.median_take_ms, report.median_model_ms);
  if (report.skeleton_groups > 1) {
    const std::string shared =
        report.most_threads > 1
            ? fmt::format(", {:.2f} ms on {} threads", report.median_groups_take_ms_most, report.most_threads)
            : "";
    out += fmt::format(
        "The index's behaviours come from {} skeleton groups: a query retargets its take onto each, {:.2f} ms "
        "from take file to query models on 1 thread{} (not in the rows below, which use one skeleton).\n\n",
        report.skeleton_groups, report.median_groups_take_ms, shared);
  }
  if (report.ceiling_speedup) {
    out += fmt::format(
        "Beside the queries, a plain arithmetic loop of about a query's size, split the same way, ran {:.2f}x "
        "faster on {} threads than on 1 (median of {} pairs): the most more threads could gain on this machine "
        "at the time.\n\n",
        *report.ceiling_speedup, report.most_threads, report.ceiling_pairs);
  }
  if (report.load_rows_ms && report.load_file_ms) {
    out += fmt::format(
        "Loading the index as it is, {} behaviours (open, behaviours, skeleton groups, ranking data; files' pages "
        "dropped from the page cache first): from its rows {:.1f} ms (+{:.1f} MB resident), from the query file "
        "{:.1f} ms (+{:.1f} MB).\n\n",
        report.load_behaviors, *report.load_rows_ms, report.load_rows_rss_mb, *report.load_file_ms, report.load_file_rss_mb);
  }
  if (!report.open_rows.empty()) out += open_table(report.open_rows) + "\n";
  if (report.candidate_build_ms) {
    out += fmt::format(
        "Candidate stage: the embedding ({} dimensions) and its nearest-neighbour graph built in {:.0f} ms; rows "
        "marked 'of N' rank only the N candidates nearest the query, with the recall of the exhaustive top 10 "
        "and the graph's own recall of the N nearest in the embedding (means over the queries). Its two files, {:.1f} MB: written in {:.0f} ms, opened in {:.1f} ms cold and "
        "{:.1f} ms cached.\n\n",
        report.candidate_dims, *report.candidate_build_ms, report.candidate_file_mb, report.candidate_write_ms,
        report.candidate_open_cold_ms, report.candidate_open_cached_ms);
  }
  out += "| method | threads | machine | median ms | of which ranking ms | ranking vs 1st thread count | reference ms | speed-up | paper |\n"
         "|---|---:|---|---:|---:|---:|---:|---:|---|\n";
  for (const auto& row : report.rows) {
    std::string name = row.method + (row.exact ? " exact" : "") + (row.jvh ? " + Jvh" : "");
    if (row.candidates > 0) {
      name += fmt::format(" of {} (recall {:.3f}, graph {:.3f})", row.candidates, row.recall.value_or(0),
                          row.graph_recall.value_or(0));
    }
    const std::string machine = row.busy_processes == 0 ? "as it was" : fmt::format("{} busy", row.busy_processes);
    out += fmt::format("| {} | {} | {} | {:.3f} | {:.3f} | {} | {} | {} | {} |\n", name, row.threads, machine, row.median_ms,
                       row.rank_median_ms, row.rank_speedup ? fmt::format("{:.2f}x", *row.rank_speedup) : "-",
                       row.baseline_median_ms ? fmt::format("{:.3f}", *row.baseline_median_ms) : "-",
                       row.baseline_median_ms ? fmt::format("{:.1f}x", *row.baseline_median_ms / row.median_ms) : "-",
                       paper_figures(row));
  }
  return out;
}

std::string bench_json(const BenchReport& report) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : report.rows) {
    rows.push_back({{"row", "ranking"},
                    {"method", row.method},
                    {"jvh", row.jvh},
                    {"exact", row.exact},
                    {"threads", row.threads},
                    {"behaviors", row.behaviors},
                    {"busy_processes", row.busy_processes},
                    {"median_ms", row.median_ms},
                    {"rank_median_ms", row.rank_median_ms},
                    {"rank_speedup", row.rank_speedup ? nlohmann::json(*row.rank_speedup) : nlohmann::json(nullptr)},
                    {"baseline_median_ms", row.baseline_median_ms ? nlohmann::json(*row.baseline_median_ms)
                                                                  : nlohmann::json(nullptr)},
                    {"candidates", row.candidates},
                    {"recall", row.recall ? nlohmann::json(*row.recall) : nlohmann::json(nullptr)},
                    {"graph_recall", row.graph_recall ? nlohmann::json(*row.graph_recall) : nlohmann::json(nullptr)}});
  }
  // With --startup: the index's own loads, then the query file's open rows.
  if (report.load_rows_ms && report.load_file_ms) {
    for (const bool file : {false, true}) {
      rows.push_back({{"row", "load"},
                      {"from", file ? "query_file" : "rows"},
                      {"behaviors", report.load_behaviors},
                      {"ms", file ? *report.load_file_ms : *report.load_rows_ms},
                      {"resident_mb", file ? report.load_file_rss_mb : report.load_rows_rss_mb}});
    }
  }
  for (const auto& r : report.open_rows) {
    rows.push_back({{"row", "open"},
                    {"method", r.method},
                    {"pages", r.cold ? "cold" : "cached"},
                    {"behaviors", r.behaviors},
                    {"file_mb", r.file_mb},
                    {"open_ms", r.open_ms},
                    {"first_query_ms", r.first_query_ms},
                    {"open_plus_first_ms", r.open_ms + r.first_query_ms},
                    {"warm_query_ms", r.warm_query_ms},
                    {"resident_mb", {{"open", r.rss_open_mb}, {"first", r.rss_first_mb}, {"warm", r.rss_warm_mb}}}});
  }
  return json_text(rows, 2) + "\n";
}

}  // namespace ps
