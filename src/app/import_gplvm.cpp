// The GP-LVM phase of import: every behaviour without a model trained with the
// current settings gets one (workers train, one thread stores each batch in one
// transaction, so a crash leaves whole batches).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <optional>
#include <thread>

#include "app/import.hpp"

namespace ps {

Expected<int> train_missing_gplvm(Index& index, const GplvmSettings& settings, int jobs,
                                  const std::function<void(int, int, double)>& progress) {
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  const auto started = std::chrono::steady_clock::now();
  const std::string key = gplvm_settings_key(settings);
  auto ids = index.behaviors_without_gplvm(key);
  if (!ids) return ids.take_error();
  const int total = static_cast<int>(ids->size());
  constexpr std::size_t kBatch = 64;  // models per transaction
  int done = 0;
  for (std::size_t first = 0; first < ids->size(); first += kBatch) {
    const std::size_t count = std::min(kBatch, ids->size() - first);
    std::vector<FeatureMatrix> features(count);
    for (std::size_t i = 0; i < count; ++i) {
      auto data = index.behavior_data((*ids)[first + i]);
      if (!data) return data.take_error();
      features[i] = std::move(data->features);
    }
    std::vector<std::pair<std::int64_t, GplvmParams>> models(count);
    std::vector<std::optional<Error>> errors(count);
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
      for (std::size_t i; (i = next.fetch_add(1)) < count;) {
        const auto frames = gplvm_training_frames(static_cast<int>(features[i].rows()), settings.frames);
        auto params = train_gplvm(features[i], frames, settings);
        if (params) {
          models[i] = {(*ids)[first + i], std::move(*params)};
        } else {
          errors[i] = params.error();
        }
      }
    };
    std::vector<std::thread> pool;
    const int threads = std::clamp(jobs, 1, static_cast<int>(count));
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& thread : pool) thread.join();
    for (std::size_t i = 0; i < count; ++i) {
      if (errors[i]) {
        Error error = *errors[i];
        error.message = fmt::format("GP-LVM of behaviour {}: {}", (*ids)[first + i], error.message);
        return error;
      }
    }
    if (auto stored = index.put_gplvm(models, key); !stored) return stored.take_error();
    done += static_cast<int>(count);
    if (progress) {
      progress(done, total, std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    }
  }
  return done;
}

}  // namespace ps
