#include "app/query.hpp"

#include <algorithm>
#include <atomic>
#include <limits>
#include <optional>

#include <nlohmann/json.hpp>

#include "core/worker_pool.hpp"
#include "features/body_features.hpp"
#include "features/resample.hpp"
#include "io/motion_file.hpp"
#include "puppet/retarget.hpp"
#include "puppet/take_file.hpp"
#include "retrieval/metric.hpp"
#include "retrieval/weights.hpp"

namespace ps {

Expected<std::shared_ptr<const Skeleton>> skeleton_from_json(const std::string& json) {
  RawSkeleton raw;
  try {
    const auto parsed = nlohmann::json::parse(json);
    for (const auto& joint : parsed.at("joints")) {
      const auto& offset = joint.at("offset_m");
      raw.add(joint.at("name").get<std::string>(), joint.at("parent").get<int>(),
              Vec3(offset.at(0).get<double>(), offset.at(1).get<double>(), offset.at(2).get<double>()),
              joint.at("end_site").get<bool>());
    }
  } catch (const nlohmann::json::exception& e) {
    return make_error(ErrorKind::bad_input, "the index's skeleton is corrupt: {}", e.what());
  }
  auto skeleton = Skeleton::build(raw);
  if (!skeleton) return skeleton.take_error();
  return std::shared_ptr<const Skeleton>(std::make_shared<Skeleton>(std::move(*skeleton)));
}

Expected<LoadedIndex> load_index(const Index& index, const RetrievalSettings& settings) {
  LoadedIndex loaded;
  loaded.feature_fps = index.feature_fps();
  auto behaviors = index.behaviors();
  if (!behaviors) return behaviors.take_error();
  if (behaviors->empty()) {
    return Error{ErrorKind::usage,
                 "the index holds no behaviours: add clips with `puppetsearch import --db FILE "
                 "PATH...`",
                 index.path().string(), 0, 0};
  }
  // Skeleton groups, the query skeleton's first (skeleton_groups.hpp).
  auto json = index.query_skeleton_json();
  if (!json) return json.take_error();
  auto skeletons = index.skeletons();
  if (!skeletons) return skeletons.take_error();
  std::optional<std::int64_t> first;
  for (const auto& s : *skeletons) {
    if (*json && s.definition == **json) first = s.id;
  }
  auto grouping = group_skeletons(*skeletons, first, kSkeletonGroupTolerance_m);
  if (!grouping) return grouping.take_error();
  // Each group's behaviours contiguous, in id order within it (one group: unchanged).
  auto group_of = [&](const BehaviorEntry& b) {
    const auto it = grouping->group_of.find(b.skeleton_id);
    return it == grouping->group_of.end() ? 0 : it->second;
  };
  std::stable_sort(behaviors->begin(), behaviors->end(),
                   [&](const BehaviorEntry& a, const BehaviorEntry& b) { return group_of(a) < group_of(b); });
  loaded.groups = std::move(grouping->groups);
  for (int b = 0; b < static_cast<int>(behaviors->size()); ++b) {
    SkeletonGroup& group = loaded.groups[static_cast<std::size_t>(group_of((*behaviors)[static_cast<std::size_t>(b)]))];
    if (group.end == 0) group.begin = b;
    group.end = b + 1;
  }
  // The GP-LVM models, whatever settings `import --gplvm` trained them with (the
  // GP-LVM metrics refuse a set that lacks any, naming `import --gplvm`).
  auto gplvm = index.gplvm_models("");
  if (!gplvm) return gplvm.take_error();
  std::vector<RetrievalModel> models;
  models.reserve(behaviors->size());
  for (const auto& behavior : *behaviors) {
    auto data = index.behavior_data(behavior.id);
    if (!data) return data.take_error();
    std::shared_ptr<const GplvmModel> latent;
    if (const auto it = gplvm->find(behavior.id); it != gplvm->end()) {
      auto model = build_gplvm_model(data->features, it->second);
      if (!model) {
        Error error = model.take_error();
        error.message = fmt::format("behaviour {}: {}", behavior.id, error.message);
        error.file = index.path().string();
        return error;
      }
      latent = std::make_shared<const GplvmModel>(std::move(*model));
    }
    models.push_back(RetrievalModel{std::move(data->features), std::move(data->pca),
                                    std::move(data->velocity_histogram), std::move(latent)});
  }
  auto set = ModelSet::build(std::move(models), settings);
  if (!set) return set.take_error();
  loaded.set = std::make_unique<ModelSet>(std::move(*set));
  loaded.behaviors = std::move(*behaviors);
  if (first) {
    loaded.query_skeleton = loaded.groups.front().skeleton;
  } else if (*json) {
    auto skeleton = skeleton_from_json(**json);
    if (!skeleton) return skeleton.take_error();
    loaded.query_skeleton = std::move(*skeleton);
  }
  return loaded;
}

namespace {

Expected<FeatureMatrix> features_of(const Clip& clip, const JointMapping* mapping) {
  auto extractor = FeatureExtractor::create(clip.skeleton, mapping);
  if (!extractor) return extractor.take_error();
  return extractor->run(clip);
}

}  // namespace

Expected<FeatureMatrix> take_features(const Take& take, std::shared_ptr<const Skeleton> skeleton,
                                      double fps, const JointMapping* mapping) {
  if (!skeleton) {
    return make_error(ErrorKind::usage,
                      "the index has no human skeleton to retarget the puppet to; import clips first");
  }
  const double length_s = take.times_s.back() - take.times_s.front();
  if (length_s < kMinQuerySeconds) {
    return Error{ErrorKind::usage,
                 fmt::format("the take lasts {:.3f} s; perform the motion for at least {} s",
                             length_s, kMinQuerySeconds),
                 take.source, 0, 0};
  }
  auto clip = retarget(take, std::move(skeleton), fps, mapping);
  if (!clip) return clip.take_error();
  return features_of(*clip, mapping);
}

Expected<FeatureMatrix> take_features(const std::filesystem::path& take_path,
                                      std::shared_ptr<const Skeleton> skeleton, double fps,
                                      const JointMapping* mapping) {
  if (!skeleton) return take_features(Take{}, nullptr, fps, mapping);
  auto take = read_take(take_path);
  if (!take) return take.take_error();
  return take_features(*take, std::move(skeleton), fps, mapping);
}

Expected<FeatureMatrix> example_features(const std::filesystem::path& path,
                                         std::optional<std::pair<int, int>> range, double fps,
                                         const ReadOptions& read, const JointMapping* mapping) {
  auto clip = read_motion(path, read);
  if (!clip) return clip.take_error();
  Clip source = std::move(*clip);
  if (range) {
    // An open end (INT_MAX) runs to the clip's last frame.
    const int end = range->second == std::numeric_limits<int>::max() ? source.frames : range->second;
    auto cut = slice(source, range->first, end);
    if (!cut) return cut.take_error();
    source = std::move(*cut);
  }
  if (source.frames < 2 || source.duration_s() < kMinQuerySeconds) {
    return Error{ErrorKind::usage,
                 fmt::format("the example lasts {:.3f} s; a query needs at least {} s",
                             source.duration_s(), kMinQuerySeconds),
                 path.string(), 0, 0};
  }
  auto resampled = resample(source, fps);
  if (!resampled) return resampled.take_error();
  return features_of(*resampled, mapping);
}

namespace {

// RankOptions of `settings` for a query whose automatic limb weights come from `model`
// (null: leave the weights to the caller).
Expected<RankOptions> rank_options(const QuerySettings& settings, const RetrievalModel* model) {
  RankOptions options;
  options.top_n = settings.top;
  options.jvh = settings.jvh;
  options.threads = settings.threads;
  if (settings.limbs == "auto") {
    if (model != nullptr) options.weights = auto_limb_weights(model->velocity_histogram);
  } else if (!settings.limbs.empty() && settings.limbs != "all") {
    auto limbs = parse_limbs(settings.limbs);
    if (!limbs) return limbs.take_error();
    options.weights = limb_weights(*limbs);
  }
  return options;
}

std::vector<QueryHit> hits_of(const LoadedIndex& index, const std::vector<Match>& matches) {
  std::vector<QueryHit> hits;
  for (const Match& match : matches) {
    hits.push_back(QueryHit{static_cast<int>(hits.size()) + 1,
                            index.behaviors[static_cast<std::size_t>(match.index)], match});
  }
  return hits;
}

}  // namespace

Expected<std::vector<QueryHit>> run_query(const LoadedIndex& index, const FeatureMatrix& query,
                                          const QuerySettings& settings) {
  WorkerPool::shared().expect(settings.threads);
  auto metric = make_metric(settings.method, settings.retrieval);
  if (!metric) return metric.take_error();
  RetrievalModel model = make_model(query);
  auto options = rank_options(settings, &model);
  if (!options) return options.take_error();
  auto matches = rank(model, *index.set, **metric, *options);
  if (!matches) return matches.take_error();
  return hits_of(index, *matches);
}

Expected<std::vector<RetrievalModel>> take_models(const LoadedIndex& index, const Take& take,
                                                  bool one_skeleton, const JointMapping* mapping,
                                                  int threads) {
  std::vector<RetrievalModel> models;
  if (one_skeleton || index.groups.size() <= 1) {
    auto features = take_features(take, index.query_skeleton, index.feature_fps, mapping);
    if (!features) return features.take_error();
    models.push_back(make_model(std::move(*features)));
    return models;
  }
  // The groups are independent (each its own retargeting, kinematics and PCA), and
  // together they cost more than a subspace ranking: shared between the threads.
  const std::size_t count = index.groups.size();
  models.resize(count);
  std::vector<std::optional<Error>> errors(count);
  std::atomic<std::size_t> next{0};
  WorkerPool::shared().run(std::clamp<int>(threads, 1, static_cast<int>(count)), [&] {
    for (std::size_t g = next.fetch_add(1); g < count; g = next.fetch_add(1)) {
      auto features = take_features(take, index.groups[g].skeleton, index.feature_fps, mapping);
      if (features) {
        models[g] = make_model(std::move(*features));
      } else {
        errors[g] = features.take_error();
      }
    }
  });
  for (auto& error : errors) {
    if (error) return std::move(*error);  // the first group's, as one thread would report
  }
  return models;
}

Expected<std::vector<Match>> rank_take(const LoadedIndex& index,
                                       const std::vector<RetrievalModel>& models,
                                       const Metric& metric, const RankOptions& options,
                                       bool auto_limbs) {
  if (models.empty() || (models.size() > 1 && models.size() != index.groups.size())) {
    return make_error(ErrorKind::internal, "{} query models for {} skeleton groups", models.size(),
                      index.groups.size());
  }
  RankOptions part = options;
  part.begin = 0;
  part.end = -1;
  if (models.size() == 1) {
    if (auto_limbs) part.weights = auto_limb_weights(models.front().velocity_histogram);
    return rank(models.front(), *index.set, metric, part);
  }
  // Scores are per behaviour (rank.hpp), so the groups' lists merge by score; each
  // group's top N holds every member of the merged top N, and once N are merged a
  // later group need not return what scores below the N-th.
  const auto better = [](const Match& a, const Match& b) {
    return a.score != b.score ? a.score > b.score : a.index < b.index;
  };
  std::vector<Match> merged;
  for (std::size_t g = 0; g < models.size(); ++g) {
    const SkeletonGroup& group = index.groups[g];
    if (group.begin == group.end) continue;
    part.begin = group.begin;
    part.end = group.end;
    if (auto_limbs) part.weights = auto_limb_weights(models[g].velocity_histogram);
    auto matches = rank(models[g], *index.set, metric, part);
    if (!matches) return matches.take_error();
    merged.insert(merged.end(), matches->begin(), matches->end());
    std::sort(merged.begin(), merged.end(), better);
    if (options.top_n > 0 && merged.size() >= static_cast<std::size_t>(options.top_n)) {
      merged.resize(static_cast<std::size_t>(options.top_n));
      part.min_score = merged.back().score;
    }
  }
  return merged;
}

Expected<std::vector<QueryHit>> run_take_query(const LoadedIndex& index, const Take& take,
                                               const QuerySettings& settings,
                                               const JointMapping* mapping) {
  // The ranking's threads get ready while the take becomes features (rank.cpp).
  WorkerPool::shared().expect(settings.threads);
  auto metric = make_metric(settings.method, settings.retrieval);
  if (!metric) return metric.take_error();
  auto options = rank_options(settings, nullptr);
  if (!options) return options.take_error();
  auto models = take_models(index, take, settings.one_skeleton, mapping, settings.threads);
  if (!models) return models.take_error();
  auto matches = rank_take(index, *models, **metric, *options, settings.limbs == "auto");
  if (!matches) return matches.take_error();
  return hits_of(index, *matches);
}

Expected<std::vector<QueryHit>> run_take_query(const LoadedIndex& index,
                                               const std::filesystem::path& take,
                                               const QuerySettings& settings,
                                               const JointMapping* mapping) {
  if (!index.query_skeleton) return run_take_query(index, Take{}, settings, mapping);
  auto read = read_take(take);
  if (!read) return read.take_error();
  return run_take_query(index, *read, settings, mapping);
}

}  // namespace ps
