// `eval`: retrieval accuracy with the simulated puppeteer (puppeteer.hpp), the
// objective counterpart of the paper's Tables 1, 2 and 5. Every target behaviour is
// performed once (the puppeteer reads only that behaviour's own motion file), the take
// goes through the whole query path (retargeting onto each skeleton group's skeleton,
// features)
// and is ranked by every configuration; a target's rank is the position of its first
// hit. Hits: the target itself and, when a trial is in the index twice (the CMU trials
// staged both as ASF/AMC and as BVH), the other copy's behaviours that cover at least
// half of the same time span.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "app/query.hpp"
#include "eval/puppeteer_choice.hpp"

namespace ps {

struct EvalConfig {
  std::string method;
  bool jvh = false;
  bool auto_limbs = false;  // --limbs auto
  std::string label() const;  // "dspm-pca+jvh", "msm (auto limbs)"
};

// Every metric make_metric supports (and, given a set, that the set has the models
// for: the GP-LVM ones need `import --gplvm`), with and without Jvh, with every limb
// weighing 1 and with --limbs auto.
std::vector<EvalConfig> default_eval_configs(const RetrievalSettings& settings, const ModelSet* set = nullptr);

struct EvalSettings {
  std::vector<EvalConfig> configs;  // empty: default_eval_configs
  int targets = 0;                  // 0: every behaviour; else a seeded sample of this many
  std::uint64_t seed = 1;           // the sample and every performance
  PuppeteerChoice puppeteer;       // which puppeteer performs, at which level
  RetrievalSettings retrieval;      // as load_index used
  ReadOptions read;                 // for reading the targets' motion files
  // For fitting the targets' clips; null: each skeleton's mapping stored in the index.
  const JointMapping* mapping = nullptr;
  // Retarget each take onto the query skeleton only, not onto each skeleton group's
  // (QuerySettings::one_skeleton).
  bool one_skeleton = false;
  // The candidate stage as QuerySettings::candidates sets it (-1 auto, 0 off, N).
  int candidates = -1;
};

struct TargetOutcome {
  int behaviour = 0;  // into LoadedIndex::behaviors
  PuppetHold hold = PuppetHold::hand;
  int moved_limbs = 0;      // 0: the whole body
  std::string format;       // the target's file extension: ".amc", ".bvh"
  std::vector<int> ranks;   // per config, 1-based
};

struct ConfigOutcome {
  EvalConfig config;
  double mean_rank = 0, median_rank = 0;
  double top1 = 0, top5 = 0, top10 = 0;  // fractions of targets
  double median_ms = 0;                  // rank() of the top 10, per query
};

struct EvalReport {
  std::string db;
  std::string puppeteer;  // PuppeteerChoice::label()
  int behaviours = 0;
  double database_s = 0;  // total duration of the behaviours
  int twins = 0;          // targets with a second copy in the index
  std::vector<ConfigOutcome> configs;
  std::vector<TargetOutcome> targets;
  std::vector<std::string> skipped;  // targets that could not be performed, and why
  double median_features_ms = 0;     // take -> retargeted clips -> features, per query
  int skeleton_groups = 1;           // query models per take (1 with one_skeleton)
};

// `progress(done, total)` after each target.
Expected<EvalReport> evaluate(const LoadedIndex& index, const EvalSettings& settings,
                              const std::function<void(int, int)>& progress = {});

// The report as a markdown document (tables beside the paper's figures) and as an SVG
// plot of each configuration's cumulative rank distribution.
std::string eval_markdown(const EvalReport& report);
std::string eval_svg(const EvalReport& report);
std::string eval_json(const EvalReport& report);
// Several runs (eval --every-puppeteer): a summary table of every configuration's
// mean rank and top 10 per run, then each run's report; JSON {"runs": [...]}, each
// run as eval_json gives it.
std::string eval_runs_markdown(const std::vector<EvalReport>& reports);
std::string eval_runs_json(const std::vector<EvalReport>& reports);

}  // namespace ps
