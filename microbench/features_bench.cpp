// Kinematics and feature throughput on every staged AMC clip (loaded once, outside
// the timing): FeatureExtractor::run over all frames, and forward_kinematics of all
// joints per frame. Both report frames per second.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <span>

#include "microbench_data.hpp"
#include "features/body_features.hpp"
#include "io/asf_amc.hpp"
#include "skeleton/kinematics.hpp"

namespace ps {
namespace {

void BM_KinematicsAndFeatures(benchmark::State& state) {
  const auto& clips = bench::staged_amc_clips();
  // One extractor per clip's skeleton and one output matrix per clip, all made
  // before timing.
  std::vector<FeatureExtractor> extractors;
  std::vector<FeatureMatrix> outputs;
  for (const Clip& clip : clips) {
    auto extractor = FeatureExtractor::create(clip.skeleton);
    if (!extractor) {
      state.SkipWithError(extractor.error().describe().c_str());
      return;
    }
    extractors.push_back(std::move(*extractor));
    outputs.emplace_back(clip.frames, kFeatureDims);
  }
  if (clips.empty()) {
    state.SkipWithError("no AMC clips under the data folder's cmu/asf-amc");
    return;
  }
  for (auto _ : state) {
    for (std::size_t i = 0; i < clips.size(); ++i) {
      extractors[i].run(clips[i], 0, outputs[i]);
      benchmark::DoNotOptimize(outputs[i].data());
    }
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * bench::total_frames(clips));
  state.counters["clips"] = static_cast<double>(clips.size());
}
BENCHMARK(BM_KinematicsAndFeatures)->Unit(benchmark::kMillisecond);

void BM_ForwardKinematicsAllJoints(benchmark::State& state) {
  const auto& clips = bench::staged_amc_clips();
  if (clips.empty()) {
    state.SkipWithError("no AMC clips under the data folder's cmu/asf-amc");
    return;
  }
  int max_joints = 0;
  for (const Clip& clip : clips) max_joints = std::max(max_joints, clip.joint_count());
  std::vector<Vec3> positions(static_cast<std::size_t>(max_joints));
  std::vector<Quat> rotations(static_cast<std::size_t>(max_joints));
  for (auto _ : state) {
    for (const Clip& clip : clips) {
      const auto n = static_cast<std::size_t>(clip.joint_count());
      for (int f = 0; f < clip.frames; ++f) {
        forward_kinematics(clip, f, std::span<Vec3>(positions.data(), n),
                           std::span<Quat>(rotations.data(), n));
        benchmark::DoNotOptimize(positions.data());
      }
    }
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * bench::total_frames(clips));
  state.counters["joints"] = static_cast<double>(max_joints);
}
BENCHMARK(BM_ForwardKinematicsAllJoints)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ps
