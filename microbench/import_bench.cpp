// End-to-end import (parse, kinematics, segmentation, index) of the staged CMU clips
// into a fresh index, with all cores; reports the index size against its float32
// feature matrices (counter size_ratio; the target is at most 2).
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>

#include "app/import.hpp"
#include "microbench_data.hpp"

namespace {

void import_folder(benchmark::State& state, const std::string& folder) {
  const auto dir = std::filesystem::temp_directory_path() / ("ps_bench_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  ps::ImportSettings settings;
  settings.inputs = {ps::bench::data_dir() / "cmu" / folder};
  settings.db = dir / "bench.db";
  std::int64_t frames = 0;
  double ratio = 0;
  for (auto _ : state) {
    state.PauseTiming();
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(settings.db.string() + suffix);
    state.ResumeTiming();
    const auto report = ps::run_import(settings, nullptr);
    if (!report || report->failed > 0) {
      state.SkipWithError("import failed");
      break;
    }
    frames = report->frames;
    state.PauseTiming();
    auto index = ps::Index::open(settings.db, false);
    const auto stats = index->stats();
    ratio = static_cast<double>(stats->file_bytes) / static_cast<double>(stats->feature_bytes);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * frames);
  state.counters["size_ratio"] = ratio;
  std::filesystem::remove_all(dir);
}

void BM_ImportAllAmc(benchmark::State& state) { import_folder(state, "asf-amc"); }
void BM_ImportEveryStagedFile(benchmark::State& state) { import_folder(state, ""); }

BENCHMARK(BM_ImportAllAmc)->Unit(benchmark::kSecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_ImportEveryStagedFile)->Unit(benchmark::kSecond)->Iterations(3)->UseRealTime();

}  // namespace
