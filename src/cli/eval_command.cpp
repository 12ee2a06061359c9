// `puppetsearch eval`: retrieval accuracy of every method with the simulated
// puppeteer (eval/evaluation.hpp), printed as markdown (or JSON) and optionally saved
// with an SVG plot of the rank distributions.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>

#include "cli/commands.hpp"
#include "core/file.hpp"
#include "eval/evaluation.hpp"

namespace ps::cli {

namespace {

struct EvalArgs {
  std::string db;
  std::string out;
  std::string methods;
  bool json = false;
  bool no_auto_limbs = false;
  std::string puppeteer = "angles";
  std::string level;
  std::optional<double> partial;
  bool every_puppeteer = false;
  EvalSettings settings;
  InputOptions input;
};

Expected<std::vector<EvalConfig>> parse_methods(const std::string& text, bool auto_limbs,
                                                const RetrievalSettings& retrieval, const ModelSet& set) {
  // Without --methods: what the index can answer; a named method must be answerable.
  std::vector<EvalConfig> all = default_eval_configs(retrieval, text.empty() ? &set : nullptr);
  std::vector<EvalConfig> chosen;
  for (auto& config : all) {
    if (config.auto_limbs && !auto_limbs) continue;
    chosen.push_back(config);
  }
  if (text.empty()) return chosen;
  std::vector<EvalConfig> filtered;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    const std::string name = text.substr(begin, end - begin);
    auto metric = make_metric(name, retrieval);
    if (!metric) return metric.take_error();
    for (const auto& config : chosen) {
      if (config.method == name) filtered.push_back(config);
    }
    begin = end + 1;
  }
  return filtered;
}

}  // namespace

Run add_eval_command(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  auto* command = app.add_subcommand(
      "eval",
      "Measure retrieval accuracy: a simulated puppeteer performs behaviours of the index and "
      "every method ranks the takes (mean rank, top 1/5/10, time per query)");
  command->add_option("--db", args->db, "index file")->required();
  command->add_option("--targets", args->settings.targets,
                      "how many behaviours to perform (a seeded sample; 0 = every one)")
      ->capture_default_str()->check(CLI::Range(0, 1000000));
  command->add_option("--seed", args->settings.seed, "seed of the sample and of every performance")
      ->capture_default_str();
  command->add_option("--methods", args->methods, "comma-separated methods (default: every available one)");
  command->add_flag("--no-auto-limbs", args->no_auto_limbs, "skip the --limbs auto variants");
  command->add_option("--puppeteer", args->puppeteer,
                      "which simulated puppeteer performs: angles (from the target's joint angles) or "
                      "effectors (from its hands' and feet's positions, parts repeated, skipped or swapped)")
      ->capture_default_str();
  command->add_option("--level", args->level,
                      "careful (every limb), novice (one or two limbs, larger errors) or, for the effectors "
                      "puppeteer, loose (a part repeated, skipped or the halves swapped); default: angles "
                      "mixes careful and partial takes, effectors is careful");
  command->add_option("--partial", args->partial,
                      "probability that the angles puppeteer, without --level, performs only one or two limbs "
                      "[0.5]")
      ->check(CLI::Range(0.0, 1.0));
  command->add_flag("--every-puppeteer", args->every_puppeteer,
                    "run every puppeteer at every level (angles careful and novice, effectors careful, novice "
                    "and loose) and report each, with a summary table");
  command->add_option("--alpha", args->settings.retrieval.alpha,
                      "eq. 9's alpha for metre-valued distances with Jvh, per square metre")
      ->capture_default_str()->check(CLI::PositiveNumber);
  command->add_option("--msm-alpha", args->settings.retrieval.msm_alpha, "eq. 9's alpha for MSM with Jvh")
      ->capture_default_str()->check(CLI::PositiveNumber);
  command->add_option("--dtw-band", args->settings.retrieval.dtw_band,
                      "DTW's Sakoe-Chiba band, a fraction of the longer sequence (1 = none)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  add_candidates_option(*command, args->settings.candidates);
  command->add_option("--fusion-weight", args->settings.retrieval.fusion_move_weight,
                      "the movement measure's (MSM's) weight against the pose measure's in fuse-dtw-msm and "
                      "fuse-dspm-msm, in (0, 100]")
      ->capture_default_str()->check(CLI::Range(1e-6, 100.0));
  command->add_flag("--one-skeleton", args->settings.one_skeleton,
                    "retarget each take onto the index's query skeleton only, instead of onto each "
                    "group of like-proportioned skeletons (query --one-skeleton)");
  command->add_option("-o,--out", args->out, "folder to write eval.md, eval.svg and eval.json into");
  command->add_flag("--json", args->json, "print JSON instead of markdown");
  add_input_options(*command, args->input);

  return [args] {
    JointMapping mapping;
    auto mapped = args->input.load_mapping(mapping);
    if (!mapped) return report(mapped.error());
    EvalSettings& settings = args->settings;
    settings.mapping = *mapped;
    settings.read = args->input.read_options();
    auto index = Index::open(args->db, false);
    if (!index) return report(index.error());
    auto loaded = load_index(*index, settings.retrieval, load_options_for(settings.candidates));
    if (!loaded) return report(loaded.error());
    auto configs = parse_methods(args->methods, !args->no_auto_limbs, settings.retrieval, *loaded->set);
    if (!configs) return report(configs.error());
    settings.configs = std::move(*configs);
    const bool terminal = ::isatty(STDERR_FILENO) != 0;
    auto progress = [terminal](int done, int total) {
      if (terminal) {
        std::fprintf(stderr, "\reval: %d of %d targets performed and ranked", done, total);
        if (done == total) std::fprintf(stderr, "\n");
      } else if (done == total || done % 50 == 0) {
        std::fprintf(stderr, "eval: %d of %d targets\n", done, total);
      }
    };
    // One puppeteer, or every puppeteer at every level (chosen before any run, so a bad
    // name fails before minutes of work).
    std::vector<PuppeteerChoice> choices;
    if (args->every_puppeteer) {
      if (!args->level.empty() || args->partial) {
        return report(make_error(ErrorKind::usage, "--every-puppeteer runs every level: leave out --level and --partial"));
      }
      for (const auto& [name, level] : {std::pair{"angles", "careful"}, std::pair{"angles", "novice"},
                                        std::pair{"effectors", "careful"}, std::pair{"effectors", "novice"},
                                        std::pair{"effectors", "loose"}}) {
        auto choice = choose_puppeteer(name, level);
        if (!choice) return report(choice.error());
        choices.push_back(std::move(*choice));
      }
    } else {
      auto choice = choose_puppeteer(args->puppeteer, args->level, args->partial);
      if (!choice) return report(choice.error());
      choices.push_back(std::move(*choice));
    }
    std::vector<EvalReport> results;
    for (const auto& choice : choices) {
      settings.puppeteer = choice;
      if (choices.size() > 1) std::fprintf(stderr, "eval: the %s puppeteer\n", choice.label().c_str());
      auto result = evaluate(*loaded, settings, progress);
      if (!result) return report(result.error());
      result->db = std::filesystem::path(args->db).filename().string();
      results.push_back(std::move(*result));
    }
    const bool single = results.size() == 1;
    const std::string markdown = single ? eval_markdown(results.front()) : eval_runs_markdown(results);
    const std::string json = single ? eval_json(results.front()) : eval_runs_json(results);
    if (!args->out.empty()) {
      const std::filesystem::path out = args->out;
      std::error_code ec;
      std::filesystem::create_directories(out, ec);
      if (ec) return report(file_error(ErrorKind::io, out.string(), "{}", "cannot create the folder: " + ec.message()));
      std::vector<std::pair<std::string, std::string>> files = {{"eval.md", markdown}, {"eval.json", json}};
      for (const auto& r : results) {
        std::string name = single ? "eval" : "eval-" + r.puppeteer;
        std::replace(name.begin(), name.end(), ' ', '-');
        files.emplace_back(name + ".svg", eval_svg(r));
      }
      for (const auto& [name, text] : files) {
        if (auto written = write_file_atomic(out / name, text); !written) return report(written.error());
      }
    }
    std::fputs(args->json ? json.c_str() : markdown.c_str(), stdout);
    return 0;
  };
}

}  // namespace ps::cli
