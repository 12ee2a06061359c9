// Reader throughput on the staged CMU files: parse_amc over cmu/asf-amc and
// parse_bvh over cmu/bvh-daz, all held in memory (file reading is not timed).
#include <benchmark/benchmark.h>

#include <map>

#include "microbench_data.hpp"
#include "io/asf_amc.hpp"
#include "io/bvh.hpp"

namespace ps {
namespace {

struct AmcInput {
  std::string name;
  std::string text;
  const AsfSkeleton* asf = nullptr;
};

void BM_ParseAmc(benchmark::State& state) {
  // ASF files parsed once; each AMC paired with its skeleton.
  std::map<std::filesystem::path, AsfSkeleton> skeletons;
  std::vector<AmcInput> inputs;
  std::int64_t bytes = 0;
  for (auto& file : bench::load("asf-amc", ".amc")) {
    auto asf_path = find_asf_for(file.path);
    if (!asf_path) continue;
    auto it = skeletons.find(*asf_path);
    if (it == skeletons.end()) {
      auto asf = read_asf(*asf_path);
      if (!asf) continue;
      it = skeletons.emplace(*asf_path, std::move(*asf)).first;
    }
    bytes += static_cast<std::int64_t>(file.text.size());
    inputs.push_back({file.path.string(), std::move(file.text), &it->second});
  }
  if (inputs.empty()) {
    state.SkipWithError("no .amc files under the data folder's cmu/asf-amc");
    return;
  }
  for (auto _ : state) {
    for (const AmcInput& input : inputs) {
      auto motion = parse_amc(input.text, input.name, *input.asf);
      if (!motion) {
        state.SkipWithError(motion.error().describe().c_str());
        return;
      }
      benchmark::DoNotOptimize(motion->values.data());
    }
  }
  state.SetBytesProcessed(state.iterations() * bytes);
  state.counters["files"] = static_cast<double>(inputs.size());
}
BENCHMARK(BM_ParseAmc)->Unit(benchmark::kMillisecond);

void BM_ParseBvh(benchmark::State& state) {
  const auto inputs = bench::load("bvh-daz", ".bvh");
  std::int64_t bytes = 0;
  for (const auto& file : inputs) bytes += static_cast<std::int64_t>(file.text.size());
  if (inputs.empty()) {
    state.SkipWithError("no .bvh files under the data folder's cmu/bvh-daz");
    return;
  }
  for (auto _ : state) {
    for (const auto& file : inputs) {
      auto clip = parse_bvh(file.text, file.path.string());
      if (!clip) {
        state.SkipWithError(clip.error().describe().c_str());
        return;
      }
      benchmark::DoNotOptimize(clip->rotations.data());
    }
  }
  state.SetBytesProcessed(state.iterations() * bytes);
  state.counters["files"] = static_cast<double>(inputs.size());
}
BENCHMARK(BM_ParseBvh)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ps
