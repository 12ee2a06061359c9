#include "eval/evaluation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>

#include "eval/measure.hpp"
#include "io/motion_file.hpp"
#include "retrieval/metric.hpp"
#include "retrieval/weights.hpp"

namespace ps {
namespace {

// The trial a file holds: its name up to the first dot ("13_11" for 13_11.amc).
std::string trial_of(const std::string& path) {
  const std::string name = std::filesystem::path(path).filename().string();
  return name.substr(0, name.find('.'));
}

// For each behaviour, the behaviours that count as finding it (itself first).
std::vector<std::vector<int>> hit_sets(const std::vector<BehaviorEntry>& behaviors, int& twins) {
  std::map<std::string, std::vector<int>> by_trial;
  for (std::size_t i = 0; i < behaviors.size(); ++i) by_trial[trial_of(behaviors[i].clip)].push_back(static_cast<int>(i));
  std::vector<std::vector<int>> hits(behaviors.size());
  twins = 0;
  for (std::size_t i = 0; i < behaviors.size(); ++i) {
    const BehaviorEntry& a = behaviors[i];
    hits[i].push_back(static_cast<int>(i));
    for (int j : by_trial[trial_of(a.clip)]) {
      const BehaviorEntry& b = behaviors[static_cast<std::size_t>(j)];
      if (b.clip == a.clip || a.fps <= 0 || b.fps <= 0) continue;
      const double overlap = std::min(a.end_frame / a.fps, b.end_frame / b.fps) -
                             std::max(a.start_frame / a.fps, b.start_frame / b.fps);
      if (overlap >= 0.5 * std::min(a.duration_s(), b.duration_s())) hits[i].push_back(j);
    }
    if (hits[i].size() > 1) ++twins;
  }
  return hits;
}

std::vector<int> pick_targets(int behaviours, int wanted, std::uint64_t seed) {
  if (wanted <= 0 || wanted >= behaviours) {
    std::vector<int> all(static_cast<std::size_t>(behaviours));
    std::iota(all.begin(), all.end(), 0);
    return all;
  }
  return sample_frames(behaviours, wanted, seed);  // ascending distinct indices
}

}  // namespace

std::string EvalConfig::label() const {
  return method + (jvh ? "+jvh" : "") + (auto_limbs ? " (auto limbs)" : "");
}

std::vector<EvalConfig> default_eval_configs(const RetrievalSettings& settings, const ModelSet* set) {
  std::vector<EvalConfig> configs;
  for (const auto auto_limbs : {false, true}) {
    for (const auto name : metric_names()) {
      auto metric = make_metric(name, settings);
      if (!metric || (set != nullptr && !(*metric)->check(*set))) continue;  // not available here
      for (const bool jvh : {false, true}) configs.push_back({std::string(name), jvh, auto_limbs});
    }
  }
  return configs;
}

Expected<EvalReport> evaluate(const LoadedIndex& index, const EvalSettings& settings,
                              const std::function<void(int, int)>& progress) {
  if (auto valid = settings.puppeteer.validate(); !valid) return valid.take_error();
  if (!index.query_skeleton) {
    return make_error(ErrorKind::usage, "the index has no human skeleton to retarget takes to");
  }
  const std::vector<EvalConfig> configs =
      settings.configs.empty() ? default_eval_configs(settings.retrieval, index.set.get()) : settings.configs;
  std::vector<std::unique_ptr<Metric>> metrics;
  for (const auto& config : configs) {
    auto metric = make_metric(config.method, settings.retrieval);
    if (!metric) return metric.take_error();
    metrics.push_back(std::move(*metric));
  }

  EvalReport report;
  report.puppeteer = settings.puppeteer.label();
  report.behaviours = index.set->size();
  for (const auto& b : index.behaviors) report.database_s += b.duration_s();
  const auto hits = hit_sets(index.behaviors, report.twins);
  const std::vector<int> targets = pick_targets(report.behaviours, settings.targets, settings.seed);

  std::vector<std::vector<double>> times(configs.size());
  std::vector<double> feature_times;
  std::map<std::string, Clip> clips;  // each motion file read once
  int done = 0;
  for (const int target : targets) {
    const BehaviorEntry& entry = index.behaviors[static_cast<std::size_t>(target)];
    auto skip = [&](const Error& error) {
      report.skipped.push_back(fmt::format("behaviour {} ({} {}:{}): {}", entry.id, entry.clip,
                                           entry.start_frame, entry.end_frame, error.describe()));
    };
    auto found = clips.find(entry.clip);
    if (found == clips.end()) {
      auto clip = read_motion(entry.clip, settings.read);
      if (!clip) {
        skip(clip.error());
        continue;
      }
      found = clips.emplace(entry.clip, std::move(*clip)).first;
    }
    auto part = slice(found->second, entry.start_frame, entry.end_frame);
    if (!part) {
      skip(part.error());
      continue;
    }
    const std::uint64_t seed = behaviour_seed(settings.seed, static_cast<int>(entry.id));
    // The clip's joints are found as its import found them (the stored mapping).
    const JointMapping* mapping = settings.mapping;
    if (mapping == nullptr) {
      const auto stored = index.stored_mappings.find(skeleton_json(*part->skeleton));
      if (stored != index.stored_mappings.end()) mapping = &stored->second;
    }
    Expected<Performance> performance = make_error(ErrorKind::usage, "no puppeteer");
    if (settings.puppeteer.kind == PuppeteerKind::angles) {
      performance = perform(*part, settings.puppeteer.angles, seed, mapping);
    } else if (auto effected = perform_effectors(*part, settings.puppeteer.effectors, seed, mapping)) {
      performance = std::move(effected->performance);
    } else {
      performance = effected.take_error();
    }
    if (!performance) {
      skip(performance.error());
      continue;
    }
    const auto started = std::chrono::steady_clock::now();
    auto models = take_models(index, performance->take, settings.one_skeleton);
    if (!models) {
      skip(models.error());
      continue;
    }
    feature_times.push_back(ms_since(started));
    report.skeleton_groups = static_cast<int>(models->size());

    TargetOutcome outcome;
    outcome.behaviour = target;
    outcome.hold = performance->hold;
    outcome.moved_limbs = static_cast<int>(performance->moved_limbs.size());
    outcome.format = std::filesystem::path(entry.clip).extension().string();
    const auto& target_hits = hits[static_cast<std::size_t>(target)];
    for (std::size_t c = 0; c < configs.size(); ++c) {
      RankOptions options;
      options.jvh = configs[c].jvh;
      options.top_n = 10;
      const auto timed = std::chrono::steady_clock::now();
      const LimbChoice limbs = configs[c].auto_limbs ? LimbChoice::automatic() : LimbChoice::all();
      QuerySettings as_query;
      as_query.method = configs[c].method;
      as_query.candidates = settings.candidates;
      const CandidateStage stage = candidate_stage(index, as_query);
      auto top = rank_groups(*index.set, index.ranges, *models, *metrics[c], options, limbs, stage);
      times[c].push_back(ms_since(timed));
      if (!top) return top.take_error();
      options.top_n = 0;
      auto all = rank_groups(*index.set, index.ranges, *models, *metrics[c], options, limbs, stage);
      if (!all) return all.take_error();
      int position = index.set->size();  // last, also when the candidate stage left it out
      for (std::size_t r = 0; r < all->size(); ++r) {
        if (std::find(target_hits.begin(), target_hits.end(), (*all)[r].index) != target_hits.end()) {
          position = static_cast<int>(r) + 1;
          break;
        }
      }
      outcome.ranks.push_back(position);
    }
    report.targets.push_back(std::move(outcome));
    if (progress) progress(++done, static_cast<int>(targets.size()));
  }
  if (report.targets.empty()) {
    return make_error(ErrorKind::bad_input, "no target could be performed{}",
                      report.skipped.empty() ? "" : ": " + report.skipped.front());
  }

  for (std::size_t c = 0; c < configs.size(); ++c) {
    ConfigOutcome outcome;
    outcome.config = configs[c];
    std::vector<double> ranks;
    for (const auto& t : report.targets) ranks.push_back(t.ranks[c]);
    const double n = static_cast<double>(ranks.size());
    outcome.mean_rank = std::accumulate(ranks.begin(), ranks.end(), 0.0) / n;
    outcome.median_rank = median(ranks);
    auto share = [&](int k) {
      return static_cast<double>(std::count_if(ranks.begin(), ranks.end(), [k](double r) { return r <= k; })) / n;
    };
    outcome.top1 = share(1);
    outcome.top5 = share(5);
    outcome.top10 = share(10);
    outcome.median_ms = median(times[c]);
    report.configs.push_back(outcome);
  }
  report.median_features_ms = median(feature_times);
  return report;
}

}  // namespace ps
