// PPCA segmentation throughput on every staged AMC clip (loaded once, outside the
// timing): segment_features on the body features computed beforehand (the
// segmentation alone), and segment_clip (features + segmentation). Both report
// frames per second and the number of behaviours found.
#include <benchmark/benchmark.h>

#include "microbench_data.hpp"
#include "io/asf_amc.hpp"
#include "segment/segment.hpp"

namespace ps {
namespace {

void BM_SegmentBodyFeatures(benchmark::State& state) {
  const auto& clips = bench::staged_amc_clips();
  if (clips.empty()) {
    state.SkipWithError("no AMC clips under the data folder's cmu/asf-amc");
    return;
  }
  std::vector<SegmentInput> inputs;
  for (const Clip& clip : clips) {
    auto input = segment_input(clip, SegmentRepresentation::body_features);
    if (!input) {
      state.SkipWithError(input.error().describe().c_str());
      return;
    }
    inputs.push_back(std::move(*input));
  }
  const SegmentSettings settings;
  std::size_t behaviours = 0;
  for (auto _ : state) {
    behaviours = 0;
    for (std::size_t i = 0; i < clips.size(); ++i) {
      auto segments = segment_features(inputs[i], PpcaWindows::from(settings, clips[i].fps));
      if (!segments) {
        state.SkipWithError(segments.error().describe().c_str());
        return;
      }
      behaviours += segments->size();
      benchmark::DoNotOptimize(segments->data());
    }
  }
  state.SetItemsProcessed(state.iterations() * bench::total_frames(clips));
  state.counters["clips"] = static_cast<double>(clips.size());
  state.counters["behaviours"] = static_cast<double>(behaviours);
}
BENCHMARK(BM_SegmentBodyFeatures)->Unit(benchmark::kMillisecond);

// The whole of segment_clip, features included, with either representation.
void BM_SegmentClip(benchmark::State& state) {
  const auto& clips = bench::staged_amc_clips();
  if (clips.empty()) {
    state.SkipWithError("no AMC clips under the data folder's cmu/asf-amc");
    return;
  }
  SegmentSettings settings;
  settings.representation = state.range(0) == 0 ? SegmentRepresentation::body_features
                                                : SegmentRepresentation::joint_quaternions;
  std::size_t behaviours = 0;
  for (auto _ : state) {
    behaviours = 0;
    for (const Clip& clip : clips) {
      auto segments = segment_clip(clip, settings);
      if (!segments) {
        state.SkipWithError(segments.error().describe().c_str());
        return;
      }
      behaviours += segments->size();
      benchmark::DoNotOptimize(segments->data());
    }
  }
  state.SetItemsProcessed(state.iterations() * bench::total_frames(clips));
  state.counters["behaviours"] = static_cast<double>(behaviours);
  state.SetLabel(state.range(0) == 0 ? "body features" : "joint quaternions");
}
BENCHMARK(BM_SegmentClip)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ps
