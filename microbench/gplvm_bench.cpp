// GP-LVM training and serving on real behaviours (see docs/benchmarks.md): every
// staged CMU AMC clip segmented as `import` does (the small database, ~256
// behaviours). BM_GplvmTrain trains each behaviour's model once (one behaviour per
// iteration, so the mean is the mean over behaviours); BM_GplvmQuery ranks the whole
// set for a query (a behaviour of the set, cycling), single thread, top 10. Setup
// prints the range of the GP-LVM distances between distinct behaviours (for
// gplvm_alpha, settings.hpp) and how many behaviours rank themselves first.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <map>

#include "app/import.hpp"
#include "microbench_data.hpp"
#include "retrieval/rank.hpp"

namespace ps {
namespace {

const std::vector<FeatureMatrix>& small_database() {
  static const std::vector<FeatureMatrix> behaviours = [] {
    std::vector<FeatureMatrix> out;
    ImportSettings settings;
    for (const auto& path : bench::files("asf-amc", ".amc")) {
      auto records = build_clip_records(path, settings, 30.0, {});
      if (!records) continue;
      for (auto& record : *records) {
        for (auto& b : record.behaviors) out.push_back(std::move(b.features));
      }
    }
    return out;
  }();
  return behaviours;
}

void BM_GplvmTrain(benchmark::State& state) {
  const auto& behaviours = small_database();
  if (behaviours.empty()) {
    state.SkipWithError("no staged CMU AMC clips");
    return;
  }
  GplvmSettings settings;
  settings.latent_dims = static_cast<int>(state.range(0));
  std::size_t next = 0;
  double iterations = 0;
  for (auto _ : state) {
    const FeatureMatrix& f = behaviours[next++ % behaviours.size()];
    GplvmTrainReport report;
    auto params = train_gplvm(f, gplvm_training_frames(static_cast<int>(f.rows()), settings.frames), settings,
                              &report);
    benchmark::DoNotOptimize(params);
    iterations += report.iterations;
  }
  state.counters["behaviours"] = static_cast<double>(behaviours.size());
  state.counters["lbfgs_iterations"] = iterations / static_cast<double>(state.iterations());
}
// Each behaviour once: the mean over the small database.
BENCHMARK(BM_GplvmTrain)->Arg(2)->Arg(5)->Iterations(256)->Unit(benchmark::kMillisecond);

const ModelSet& gplvm_set() {
  static const ModelSet set = [] {
    std::vector<RetrievalModel> models;
    for (const FeatureMatrix& f : small_database()) {
      RetrievalModel m = make_model(f);
      auto params = train_gplvm(f, gplvm_training_frames(static_cast<int>(f.rows()), 50), GplvmSettings{});
      if (params) {
        auto model = build_gplvm_model(f, *params);
        if (model) m.gplvm = std::make_shared<const GplvmModel>(std::move(*model));
      }
      models.push_back(std::move(m));
    }
    auto built = ModelSet::build(std::move(models), {});
    if (!built) return ModelSet{};
    // Distances between distinct behaviours, for gplvm_alpha.
    for (std::string_view name : {"sm-gplvm", "dspm-gplvm"}) {
      auto metric = make_metric(name, {});
      std::vector<double> all;
      for (int q = 0; q < built->size(); q += 8) {
        RankOptions options;
        options.top_n = 0;
        auto ranked = rank(built->as_query(q), *built, **metric, options);
        if (!ranked) continue;
        for (const Match& m : *ranked) {
          if (m.index != q) all.push_back(m.distance);
        }
      }
      // Self-retrieval: every behaviour queried by its own features, rank of itself.
      int first = 0, top3 = 0;
      for (int q = 0; q < built->size(); ++q) {
        RankOptions options;
        options.top_n = 3;
        auto ranked = rank(built->as_query(q), *built, **metric, options);
        if (!ranked || ranked->empty()) continue;
        first += ranked->front().index == q;
        for (const Match& m : *ranked) top3 += m.index == q;
      }
      std::fprintf(stderr, "%s self-retrieval: %d of %d first, %d in the top 3\n", std::string(name).c_str(),
                   first, built->size(), top3);
      std::sort(all.begin(), all.end());
      if (!all.empty()) {
        std::fprintf(stderr, "%s distance between distinct behaviours: min %.1f median %.1f p95 %.1f max %.1f\n",
                     std::string(name).c_str(), all.front(), all[all.size() / 2], all[all.size() * 95 / 100],
                     all.back());
      }
    }
    return std::move(*built);
  }();
  return set;
}

void BM_GplvmQuery(benchmark::State& state, const std::string& method, bool jvh) {
  const ModelSet& set = gplvm_set();
  if (set.size() == 0 || set.missing_gplvm() > 0) {
    state.SkipWithError("no GP-LVM models");
    return;
  }
  auto metric = make_metric(method, {});
  RankOptions options;
  options.top_n = 10;
  options.jvh = jvh;
  int q = 0;
  for (auto _ : state) {
    auto ranked = rank(set.as_query(q), set, **metric, options);
    benchmark::DoNotOptimize(ranked);
    q = (q + 17) % set.size();
  }
  state.counters["behaviours"] = set.size();
}
BENCHMARK_CAPTURE(BM_GplvmQuery, sm_gplvm, std::string("sm-gplvm"), false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GplvmQuery, sm_gplvm_jvh, std::string("sm-gplvm"), true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GplvmQuery, dspm_gplvm, std::string("dspm-gplvm"), false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GplvmQuery, dspm_gplvm_jvh, std::string("dspm-gplvm"), true)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ps
