#include "app/query.hpp"

#include <algorithm>
#include <atomic>
#include <climits>
#include <optional>

#include <cstdio>

#include <unistd.h>

#include "app/query_file.hpp"
#include "core/worker_pool.hpp"
#include "features/resample.hpp"
#include "io/motion_file.hpp"
#include "puppet/take_file.hpp"

namespace ps {

Expected<std::shared_ptr<const QuerySkeleton>> LoadedIndex::take_skeleton() const {
  if (query_skeleton) return query_skeleton;
  if (query_skeleton_error) return *query_skeleton_error;
  return make_error(ErrorKind::usage,
                    "the index has no human skeleton to retarget the puppet to; import clips first");
}

namespace {

// Every behaviour's rows from the index, as a ModelSet (the path without a query file).
Expected<ModelSet> build_model_set(const Index& index, const std::vector<BehaviorEntry>& behaviors,
                                   const std::unordered_map<std::int64_t, GplvmParams>& gplvm,
                                   const RetrievalSettings& settings) {
  std::vector<RetrievalModel> models;
  models.reserve(behaviors.size());
  for (const auto& behavior : behaviors) {
    auto data = index.behavior_data(behavior.id);
    if (!data) return data.take_error();
    std::shared_ptr<const GplvmModel> latent;
    if (const auto it = gplvm.find(behavior.id); it != gplvm.end()) {
      auto model = build_gplvm_model(data->features, it->second);
      if (!model) {
        return with_context(model.take_error(), fmt::format("behaviour {}", behavior.id),
                            index.path().string());
      }
      latent = std::make_shared<const GplvmModel>(std::move(*model));
    }
    models.push_back(RetrievalModel{std::move(data->features), std::move(data->pca),
                                    std::move(data->velocity_histogram), std::move(latent)});
  }
  return ModelSet::build(std::move(models), settings);
}

}  // namespace

Expected<LoadedIndex> load_index(const Index& index, const RetrievalSettings& settings,
                                 const LoadOptions& options) {
  LoadedIndex loaded;
  loaded.feature_fps = index.feature_fps();
  auto behaviors = index.behaviors();
  if (!behaviors) return behaviors.take_error();
  if (behaviors->empty()) {
    return file_error(ErrorKind::usage, index.path().string(),
                      "the index holds no behaviours: add clips with `puppetsearch import --db "
                      "FILE PATH...`");
  }
  // Skeleton groups, the query skeleton's first (skeleton_groups.hpp), each with its
  // retargeter and extractor built here once.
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
  loaded.stored_mappings = std::move(grouping->stored_mappings);
  loaded.ranges.resize(loaded.groups.size());
  for (int b = 0; b < static_cast<int>(behaviors->size()); ++b) {
    GroupRange& range = loaded.ranges[static_cast<std::size_t>(group_of((*behaviors)[static_cast<std::size_t>(b)]))];
    if (range.end == 0) range.begin = b;
    range.end = b + 1;
  }
  // The GP-LVM models, whatever settings `import --gplvm` trained them with (the
  // GP-LVM metrics refuse a set that lacks any, naming `import --gplvm`).
  auto gplvm = index.gplvm_models("");
  if (!gplvm) return gplvm.take_error();
  // The precomputed query file when it was built from this content (query_file.hpp);
  // not for GP-LVM models, which it does not hold.
  std::optional<QueryFileKey> key;
  if (gplvm->empty() && options.use_query_file) {
    auto token = index.content_token();
    if (!token) return token.take_error();
    if (*token) key = query_file_key(**token, behaviors_fingerprint(*behaviors), index.feature_fps(), settings);
  }
  const auto file = query_file_path(index.path());
  if (key) {
    auto mapped = open_query_file(file, *key);
    if (mapped) {
      loaded.set = std::make_unique<ModelSet>(std::move(*mapped));
      loaded.from_query_file = true;
    } else if (mapped.error().kind != ErrorKind::io) {  // an absent file needs no word
      std::fprintf(stderr, "puppetsearch: not using %s; loading from the index\n", mapped.error().describe().c_str());
    }
  }
  if (!loaded.set) {
    auto set = build_model_set(index, *behaviors, *gplvm, settings);
    if (!set) return set.take_error();
    loaded.set = std::make_unique<ModelSet>(std::move(*set));
    // Where the index's folder can be written, for the next load.
    const auto folder = index.path().has_parent_path() ? index.path().parent_path() : std::filesystem::path(".");
    if (key && ::access(folder.c_str(), W_OK) == 0) {
      if (auto written = write_query_file(file, *key, *loaded.set); !written) {
        std::fprintf(stderr, "puppetsearch: %s\n", written.error().describe().c_str());
      }
    }
  }

  if (loaded.set->size() >= options.candidates_from) {
    auto stage = load_candidates(index.path(), *loaded.set, key);
    if (!stage) return stage.take_error();
    loaded.candidates = std::move(*stage);
  }

  loaded.behaviors = std::move(*behaviors);
  if (first) {
    loaded.query_skeleton = loaded.groups.front().query;
    loaded.query_skeleton_error = loaded.groups.front().unmapped;
  } else if (*json) {
    auto stored = skeleton_from_json(**json);
    if (!stored) return stored.take_error();
    auto query = QuerySkeleton::create(std::move(*stored));
    if (query) {
      loaded.query_skeleton = std::move(*query);
    } else {
      loaded.query_skeleton_error = query.take_error();
    }
  }
  return loaded;
}

Status check_query_duration(double seconds, const std::string& source, std::string_view what) {
  if (!(seconds <= kMaxQuerySeconds)) {  // NaN too
    return file_error(ErrorKind::bad_input, source, "the {} lasts {:.1f} s; a query may last at most {:.0f} s (cut it shorter)",
                      what, seconds, kMaxQuerySeconds);
  }
  return ok();
}

Status check_query_duration(const Take& take) {
  if (take.times_s.empty()) return ok();  // too short is the take check's to say
  return check_query_duration(take.times_s.back() - take.times_s.front(), take.source, "take");
}

Expected<FeatureMatrix> take_features(const LoadedIndex& index, const Take& take) {
  if (auto fits = check_query_duration(take); !fits) return fits.take_error();
  auto skeleton = index.take_skeleton();
  if (!skeleton) return skeleton.take_error();
  return (*skeleton)->take_features(take, index.feature_fps, kMinQuerySeconds);
}

Expected<FeatureMatrix> take_features(const LoadedIndex& index, const std::filesystem::path& path) {
  auto skeleton = index.take_skeleton();  // before the file: no skeleton is the first problem
  if (!skeleton) return skeleton.take_error();
  auto take = read_take(path);
  if (!take) return take.take_error();
  return take_features(index, *take);
}

Expected<FeatureMatrix> example_features(const LoadedIndex& index, const std::filesystem::path& path,
                                         std::optional<std::pair<int, int>> range,
                                         const ReadOptions& read, const JointMapping* mapping) {
  auto clip = read_motion(path, read);
  if (!clip) return clip.take_error();
  Clip source = std::move(*clip);
  if (range) {
    // An open end (INT_MAX) runs to the clip's last frame.
    const int end = range->second == INT_MAX ? source.frames : range->second;
    if (range->first < 0 || range->first >= end || end > source.frames) {
      return file_error(ErrorKind::usage, path.string(),
                        "--range {}:{} is outside the clip's {} frames (0:{}, END exclusive)",
                        range->first, range->second == INT_MAX ? std::string() : std::to_string(end),
                        source.frames, source.frames);
    }
    auto cut = slice(source, range->first, end);
    if (!cut) return cut.take_error();
    source = std::move(*cut);
  }
  if (source.frames < 2 || source.duration_s() < kMinQuerySeconds) {
    return file_error(ErrorKind::usage, path.string(),
                      "the example lasts {:.3f} s; a query needs at least {} s", source.duration_s(),
                      kMinQuerySeconds);
  }
  if (!(source.duration_s() <= kMaxQuerySeconds)) {
    return file_error(ErrorKind::usage, path.string(),
                      "the example lasts {:.1f} s; a query may last at most {:.0f} s (choose a span with "
                      "--range START:END)",
                      source.duration_s(), kMaxQuerySeconds);
  }
  if (mapping == nullptr && !index.stored_mappings.empty()) {
    const auto stored = index.stored_mappings.find(skeleton_json(*source.skeleton));
    if (stored != index.stored_mappings.end()) mapping = &stored->second;
  }
  auto resampled = resample(source, index.feature_fps);
  if (!resampled) return resampled.take_error();
  auto extractor = FeatureExtractor::create(resampled->skeleton, mapping);
  if (!extractor) return with_context(extractor.take_error(), "", path.string());
  return extractor->run(*resampled);
}

CandidateStage candidate_stage(const LoadedIndex& index, const QuerySettings& settings) {
  if (!index.candidates || settings.candidates == 0) return {};
  if (settings.candidates > 0) return {index.candidates.get(), settings.candidates};
  if (settings.method != "dtw" && settings.method != "fuse-dtw-msm") return {};
  return {index.candidates.get(), default_candidate_count(index.set->size())};
}

namespace {

RankOptions rank_options(const QuerySettings& settings) {
  RankOptions options;
  options.top_n = settings.top;
  options.jvh = settings.jvh;
  options.threads = settings.threads;
  return options;
}

Expected<std::vector<QueryHit>> hits_of(const LoadedIndex& index, Expected<std::vector<Match>> matches) {
  if (!matches) return matches.take_error();
  std::vector<QueryHit> hits;
  for (const Match& match : *matches) {
    hits.push_back(QueryHit{static_cast<int>(hits.size()) + 1,
                            index.behaviors[static_cast<std::size_t>(match.index)], match});
  }
  return hits;
}

}  // namespace

Expected<std::vector<QueryHit>> run_query(const LoadedIndex& index, const FeatureMatrix& query,
                                          const QuerySettings& settings) {
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  auto metric = make_metric(settings.method, settings.retrieval);
  if (!metric) return metric.take_error();
  const auto one_model = [&]() -> Expected<std::vector<RetrievalModel>> {
    std::vector<RetrievalModel> models;
    models.push_back(make_model(query));
    return models;
  };
  return hits_of(index, rank_groups(*index.set, {}, one_model, **metric, rank_options(settings),
                                    settings.limbs, candidate_stage(index, settings)));
}

Expected<std::vector<RetrievalModel>> take_models(const LoadedIndex& index, const Take& take,
                                                  bool one_skeleton, int threads) {
  if (auto fits = check_query_duration(take); !fits) return fits.take_error();
  std::vector<RetrievalModel> models;
  if (one_skeleton || index.groups.size() <= 1) {
    auto features = take_features(index, take);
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
      const SkeletonGroup& group = index.groups[g];
      if (!group.query) {  // a leader whose joints cannot be found: say why
        errors[g] = group.unmapped ? *group.unmapped : make_error(ErrorKind::internal, "group {} has no skeleton", g);
        continue;
      }
      auto features = group.query->take_features(take, index.feature_fps, kMinQuerySeconds);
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

Expected<std::vector<QueryHit>> run_take_query(const LoadedIndex& index, const Take& take,
                                               const QuerySettings& settings, FeatureMatrix* query_features) {
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  if (auto fits = check_query_duration(take); !fits) return fits.take_error();
  auto metric = make_metric(settings.method, settings.retrieval);
  if (!metric) return metric.take_error();
  // The first model is the take on the query skeleton when that skeleton leads the
  // first group, or when the take goes onto it alone (take_models).
  const bool first_is_query = settings.one_skeleton || index.groups.size() <= 1 ||
                              (index.query_skeleton && index.groups.front().query == index.query_skeleton);
  bool kept = false;
  // The ranking's threads get ready while the take becomes features (group_rank.hpp).
  const auto models = [&]() -> Expected<std::vector<RetrievalModel>> {
    auto made = take_models(index, take, settings.one_skeleton, settings.threads);
    if (made && query_features != nullptr && first_is_query && !made->empty()) {
      *query_features = made->front().features;
      kept = true;
    }
    return made;
  };
  auto hits = hits_of(index, rank_groups(*index.set, index.ranges, models, **metric,
                                         rank_options(settings), settings.limbs, candidate_stage(index, settings)));
  if (hits && query_features != nullptr && !kept) {
    // No query skeleton to put it on (its joints not found): left empty, the hits stand.
    auto features = take_features(index, take);
    *query_features = features ? std::move(*features) : FeatureMatrix();
  }
  return hits;
}

Expected<std::vector<QueryHit>> run_take_query(const LoadedIndex& index,
                                               const std::filesystem::path& take,
                                               const QuerySettings& settings) {
  if (auto skeleton = index.take_skeleton(); !skeleton) return skeleton.take_error();
  auto read = read_take(take);
  if (!read) return read.take_error();
  return run_take_query(index, *read, settings);
}

}  // namespace ps
