// Retrieval ranking speed (see docs/benchmarks.md): each metric's rank() over 3065
// behaviours (3 s windows of real CMU clips, replicated with small perturbations, the
// size of the paper's large database), on 1 and 2 threads, top 10 (a few rows with
// automatic limb weights, the query default), against the
// straightforward Eigen implementation of the same metric (retrieval/reference.hpp)
// timed in the same run: counter `ref_ms` is the reference's time per query and
// `speedup` the ratio. Agreement of the two is asserted in tests/retrieval, not here.
// Setup also prints the range of each metric's distance between distinct real windows.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <random>

#include "microbench_data.hpp"
#include "core/worker_pool.hpp"
#include "eval/measure.hpp"
#include "features/body_features.hpp"
#include "features/resample.hpp"
#include "io/motion_file.hpp"
#include "retrieval/rank.hpp"
#include "retrieval/reference.hpp"
#include "retrieval/weights.hpp"

namespace ps {
namespace {

constexpr int kBehaviours = 3065;
constexpr int kWindow = 90;  // 3 s at 30 Hz

std::vector<FeatureMatrix> load_windows() {
  std::vector<FeatureMatrix> out;
  const char* names[] = {"14/14_06", "13/13_30", "02/02_01", "05/05_02", "06/06_12",
                         "09/09_11", "10/10_04", "16/16_02", "49/49_03", "55/55_01"};
  for (const char* name : names) {
    auto clip = read_motion(bench::data_dir() / "cmu" / "asf-amc" / (std::string(name) + ".amc"));
    if (!clip) continue;
    auto extractor = FeatureExtractor::create(clip->skeleton);
    auto resampled = resample(*clip, 30.0);
    if (!extractor || !resampled) continue;
    const FeatureMatrix f = extractor->run(*resampled);
    for (Eigen::Index first = 0; first + kWindow <= f.rows(); first += kWindow) {
      out.push_back(f.middleRows(first, kWindow));
    }
  }
  return out;
}

void print_ranges(const std::vector<FeatureMatrix>& windows) {
  std::vector<RetrievalModel> models;
  for (const auto& w : windows) models.push_back(make_model(w));
  auto set = ModelSet::build(models, {});
  if (!set) return;
  const RetrievalSettings settings;
  for (std::string_view name : {"dspm-pca", "sm-pca", "msm", "dtw"}) {
    std::vector<double> all, nearest;
    for (int q = 0; q < set->size(); q += 3) {
      double best = 1e300;
      for (int b = 0; b < set->size(); ++b) {
        if (b == q) continue;
        const double d = reference_distance(name, set->as_query(q), *set, b, settings, nullptr);
        all.push_back(d);
        best = std::min(best, d);
      }
      nearest.push_back(best);
    }
    std::sort(all.begin(), all.end());
    std::sort(nearest.begin(), nearest.end());
    auto pct = [](const std::vector<double>& v, double p) { return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))]; };
    std::fprintf(stderr, "%-8s distinct windows: min %.3f p5 %.3f median %.3f p95 %.3f max %.3f; nearest other: median %.3f\n",
                 std::string(name).c_str(), all.front(), pct(all, 0.05), pct(all, 0.5), pct(all, 0.95), all.back(),
                 pct(nearest, 0.5));
  }
}

struct Fixture {
  std::vector<RetrievalModel> queries;
  ModelSet set;
  bool ok = false;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture out;
    const auto windows = load_windows();
    if (windows.empty()) return out;
    std::fprintf(stderr, "%zu real 3 s windows\n", windows.size());
    print_ranges(windows);
    std::mt19937 rng(42);
    std::normal_distribution<float> noise(0.0f, 0.01f);
    std::vector<RetrievalModel> models;
    for (int b = 0; b < kBehaviours; ++b) {
      FeatureMatrix w = windows[static_cast<std::size_t>(b) % windows.size()];
      if (b >= static_cast<int>(windows.size())) {
        for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] += noise(rng);
      }
      models.push_back(make_model(std::move(w)));
    }
    auto set = ModelSet::build(std::move(models), {});
    if (!set) return out;
    out.set = std::move(*set);
    // Queries not in the set: second halves of windows, slightly perturbed.
    for (std::size_t q = 0; q < windows.size(); q += windows.size() / 8 + 1) {
      FeatureMatrix half = windows[q].bottomRows(60);
      for (Eigen::Index i = 0; i < half.size(); ++i) half.data()[i] += noise(rng);
      out.queries.push_back(make_model(std::move(half)));
    }
    out.ok = true;
    return out;
  }();
  return f;
}

// The fixture, or null once the benchmark is marked skipped for want of data.
const Fixture* ready_fixture(benchmark::State& state) {
  const Fixture& f = fixture();
  if (f.ok) return &f;
  state.SkipWithError("no CMU clips under the data folder");
  return nullptr;
}

double reference_ms(const std::string& name, bool jvh, bool auto_limbs) {
  static std::map<std::string, double> cache;
  const std::string key = name + (jvh ? "+jvh" : "") + (auto_limbs ? "+limbs" : "");
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const Fixture& f = fixture();
  RankOptions options;
  options.jvh = jvh;
  if (auto_limbs) options.weights = auto_limb_weights(f.queries.front().velocity_histogram);
  const auto start = std::chrono::steady_clock::now();
  auto ranked = reference_rank(name, f.queries.front(), f.set, {}, options);
  benchmark::DoNotOptimize(ranked);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  cache[key] = ms;
  return ms;
}

void BM_Rank(benchmark::State& state, const std::string& name, bool jvh, int threads, bool auto_limbs) {
  const Fixture* ready = ready_fixture(state);
  if (ready == nullptr) return;
  const Fixture& f = *ready;
  auto metric = make_metric(name, {});
  RankOptions options;
  options.jvh = jvh;
  options.threads = threads;
  std::size_t q = 0;
  double total_ms = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    if (auto_limbs) options.weights = auto_limb_weights(f.queries[q].velocity_histogram);
    auto ranked = rank(f.queries[q], f.set, **metric, options);
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!ranked) {
      state.SkipWithError(ranked.error().describe().c_str());
      return;
    }
    benchmark::DoNotOptimize(ranked->data());
    q = (q + 1) % f.queries.size();
  }
  const double ref = reference_ms(name, jvh, auto_limbs);
  state.counters["ref_ms"] = ref;
  state.counters["speedup"] = ref / (total_ms / static_cast<double>(state.iterations()));
}

// The same rankings on 1 and on 2 threads, paired as `bench` pairs them: each
// iteration ranks one query on both counts back to back (the order alternating), each
// after an untimed run of the next query on that count, so that the machine's slower
// moments fall on both alike and each finds the caches as queries on its own count
// leave them (a warm-up on the same query would leave its candidates cached).
// Counters: one_ms and two_ms (medians) and speedup (the median of the paired ratios).
void BM_RankTwoThreads(benchmark::State& state, const std::string& name, bool jvh) {
  const Fixture* ready = ready_fixture(state);
  if (ready == nullptr) return;
  const Fixture& f = *ready;
  auto metric = make_metric(name, {});
  RankOptions options;
  options.jvh = jvh;
  std::vector<double> one, two, ratios;
  std::size_t i = 0;
  for (auto _ : state) {
    const RetrievalModel& query = f.queries[i % f.queries.size()];
    double ms[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
      const int c = (k + static_cast<int>(i % 2)) % 2;
      options.threads = c + 1;
      WorkerPool::shared().expect(options.threads);
      benchmark::DoNotOptimize(rank(f.queries[(i + 1) % f.queries.size()], f.set, **metric, options));
      const auto start = std::chrono::steady_clock::now();
      auto ranked = rank(query, f.set, **metric, options);
      ms[c] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      if (!ranked) {
        state.SkipWithError(ranked.error().describe().c_str());
        return;
      }
      benchmark::DoNotOptimize(ranked->data());
    }
    one.push_back(ms[0]);
    two.push_back(ms[1]);
    ratios.push_back(ms[0] / ms[1]);
    ++i;
  }
  state.counters["one_ms"] = median(one);
  state.counters["two_ms"] = median(two);
  state.counters["speedup"] = median(ratios);
}

// The lower bounds alone (the bulk of a subspace query) over the first `count`
// behaviours, on one thread or split in halves between two: 256 fit in the L2 cache,
// 3065 do not, so the rows show whether the pass is limited by arithmetic or by
// memory, and how it scales on two cores. items_per_second: behaviours.
void BM_Bounds(benchmark::State& state, const std::string& name, int count, int threads) {
  const Fixture* ready = ready_fixture(state);
  if (ready == nullptr) return;
  const Fixture& f = *ready;
  auto metric = make_metric(name, {});
  const auto prepared = (*metric)->prepare(f.queries.front(), f.set, nullptr);
  std::vector<double> bounds(static_cast<std::size_t>(f.set.size()));
  const int half = count / (2 * ModelSet::kLanes) * ModelSet::kLanes;
  for (auto _ : state) {
    if (threads == 1) {
      prepared->lower_bounds_part(bounds, 0, count);
    } else {
      std::atomic<int> which{0};
      WorkerPool::shared().run(2, [&] {
        if (which.fetch_add(1) == 0) {
          prepared->lower_bounds_part(bounds, 0, half);
        } else {
          prepared->lower_bounds_part(bounds, half, count);
        }
      });
    }
    benchmark::DoNotOptimize(bounds.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * count);
}

BENCHMARK_CAPTURE(BM_RankTwoThreads, dspm_pca, std::string("dspm-pca"), false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_RankTwoThreads, dspm_pca_jvh, std::string("dspm-pca"), true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_RankTwoThreads, sm_pca, std::string("sm-pca"), false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_RankTwoThreads, msm, std::string("msm"), false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_RankTwoThreads, msm_jvh, std::string("msm"), true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_RankTwoThreads, dtw, std::string("dtw"), false)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_CAPTURE(BM_Bounds, msm_256, std::string("msm"), 256, 1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Bounds, msm_3065, std::string("msm"), kBehaviours, 1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Bounds, msm_3065_2threads, std::string("msm"), kBehaviours, 2)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Bounds, dspm_pca_256, std::string("dspm-pca"), 256, 1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Bounds, dspm_pca_3065, std::string("dspm-pca"), kBehaviours, 1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Bounds, dspm_pca_3065_2threads, std::string("dspm-pca"), kBehaviours, 2)->Unit(benchmark::kMicrosecond)->UseRealTime();

BENCHMARK_CAPTURE(BM_Rank, dspm_pca, std::string("dspm-pca"), false, 1, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, dspm_pca_2threads, std::string("dspm-pca"), false, 2, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, dspm_pca_jvh, std::string("dspm-pca"), true, 1, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, dspm_pca_jvh_2threads, std::string("dspm-pca"), true, 2, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, sm_pca, std::string("sm-pca"), false, 1, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, sm_pca_2threads, std::string("sm-pca"), false, 2, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, msm, std::string("msm"), false, 1, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, msm_2threads, std::string("msm"), false, 2, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, msm_jvh, std::string("msm"), true, 1, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, msm_jvh_2threads, std::string("msm"), true, 2, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, dspm_pca_jvh_auto_limbs, std::string("dspm-pca"), true, 1, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, msm_auto_limbs, std::string("msm"), false, 1, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, dtw, std::string("dtw"), false, 1, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Rank, dtw_2threads, std::string("dtw"), false, 2, false)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace ps
