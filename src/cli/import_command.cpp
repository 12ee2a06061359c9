// `puppetsearch import --db FILE PATH...`: segment motion files into behaviours and
// store them, with what retrieval needs, in the index.
#include <cstdio>
#include <memory>

#include <unistd.h>

#include "app/import.hpp"
#include "app/query.hpp"
#include "cli/commands.hpp"
#include "features/feature_joints.hpp"

namespace ps::cli {

namespace {

struct ImportArgs {
  std::string db;
  std::vector<std::string> inputs;
  std::string descriptions;
  int jobs = 0;
  bool rebuild = false;
  bool quiet = false;
  double fps = 30.0;
  std::string query_skeleton;
  InputOptions input;
  SegmentSettings segmentation;
  bool gplvm = false;
  GplvmSettings gplvm_settings;
};

std::string format_eta(double seconds) {
  if (seconds < 0 || seconds > 360000) return "--";
  const int s = static_cast<int>(seconds + 0.5);
  return s >= 60 ? fmt::format("{}m{:02}s", s / 60, s % 60) : fmt::format("{}s", s);
}

}  // namespace

Run add_import_command(CLI::App& app) {
  auto args = std::make_shared<ImportArgs>();
  auto* command = app.add_subcommand(
      "import", "Segment motion files (.bvh, .amc with its .asf) into behaviours and store them "
                "in the index; unchanged files are skipped, changed ones replaced");
  command->add_option("--db", args->db, "index file (created if missing)")->required();
  command->add_option("PATH", args->inputs, "files or folders (searched recursively)")->required();
  command->add_option("--descriptions", args->descriptions,
                      "tab-separated descriptions: 'trial<TAB>description' lines (CMU's index.tsv), and "
                      "'trial<TAB>FROM-TO<TAB>description' lines labelling seconds FROM to TO of a trial, "
                      "which the behaviours cut there show; re-applied to files already imported");
  command->add_option("-j,--jobs", args->jobs, "parallel workers (default: all cores)")
      ->check(CLI::Range(1, 256));
  command->add_flag("--rebuild", args->rebuild,
                    "recompute everything into a new file, replacing the old one when complete");
  command->add_option("--fps", args->fps, "index frame rate for a new index (default 30)")
      ->check(CLI::Range(1.0, 240.0));
  command->add_option("--query-skeleton", args->query_skeleton,
                      "skeleton name whose group puppet queries are retargeted to first, and the "
                      "only one with query --one-skeleton (default: the most common subject's)");
  command->add_flag("-q,--quiet", args->quiet, "no progress output, only errors and the summary");
  auto& seg = args->segmentation;
  command->add_option("--segment-window", seg.model_window_s,
                      "PPCA segmentation: initial model window K, seconds")->capture_default_str();
  command->add_option("--segment-test-window", seg.test_window_s,
                      "PPCA segmentation: test window T, seconds")->capture_default_str();
  command->add_option("--segment-step", seg.step_s, "PPCA segmentation: step, seconds")
      ->capture_default_str();
  command->add_option("--segment-variance", seg.variance_kept,
                      "PPCA segmentation: share of variance kept by the model")->capture_default_str();
  command->add_option("--segment-ratio", seg.peak_ratio,
                      "PPCA segmentation: cut at a peak of H once it exceeds this many times the "
                      "segment's lowest (0: use --segment-threshold, the per-step rule of Barbic et al.)")
      ->capture_default_str();
  command->add_option("--segment-threshold", seg.peak_threshold,
                      "PPCA segmentation: peak threshold R on dH, with --segment-ratio 0")->capture_default_str();
  command->add_flag("--gplvm", args->gplvm,
                    "also train a GP-LVM per behaviour for sm-gplvm and dspm-gplvm (only "
                    "behaviours without one, or whose model has other settings)");
  command->add_option("--gplvm-dims", args->gplvm_settings.latent_dims,
                      "GP-LVM latent dimensions (the paper: 2, also tried 5)")
      ->capture_default_str()->check(CLI::Range(1, 10));
  command->add_option("--gplvm-frames", args->gplvm_settings.frames,
                      "GP-LVM training frames per behaviour, evenly spaced")
      ->capture_default_str()->check(CLI::Range(2, 2000));
  add_input_options(*command, args->input);

  return [args] {
    JointMapping mapping;
    ImportSettings settings;
    auto mapped = args->input.load_mapping(mapping);
    if (!mapped) return report(mapped.error());
    settings.mapping = *mapped;
    for (const auto& input : args->inputs) settings.inputs.push_back(resolve_input(input));
    settings.db = args->db;
    if (!args->descriptions.empty()) settings.descriptions = resolve_input(args->descriptions);
    settings.jobs = args->jobs;
    settings.rebuild = args->rebuild;
    settings.feature_fps = args->fps;
    settings.segmentation = args->segmentation;
    settings.read = args->input.read_options();
    settings.gplvm = args->gplvm;
    settings.gplvm_settings = args->gplvm_settings;

    const bool tty = ::isatty(STDERR_FILENO) != 0 && !args->quiet;
    auto progress = [&](const ImportProgress& step) {
      if (step.outcome == ImportProgress::Outcome::failed) {
        if (tty) std::fprintf(stderr, "\r\033[K");
        std::fprintf(stderr, "puppetsearch: skipped %s\n", step.message.c_str());
      }
      if (args->quiet) return;
      const double rate = step.elapsed_s > 0 ? static_cast<double>(step.frames_done) / step.elapsed_s : 0.0;
      if (tty) {
        const int width = 30;
        const int filled = step.files_total > 0 ? width * step.files_done / step.files_total : width;
        const double per_file = step.files_done > 0 ? step.elapsed_s / step.files_done : 0;
        std::fprintf(stderr, "\r\033[K[%s%s] %d/%d files  %.0f frames/s  ETA %s",
                     std::string(static_cast<std::size_t>(filled), '#').c_str(),
                     std::string(static_cast<std::size_t>(width - filled), '.').c_str(),
                     step.files_done, step.files_total, rate,
                     format_eta(per_file * (step.files_total - step.files_done)).c_str());
        std::fflush(stderr);
      } else if (step.outcome != ImportProgress::Outcome::failed) {
        std::fprintf(stderr, "[%d/%d] %s %s: %s\n", step.files_done, step.files_total,
                     step.outcome == ImportProgress::Outcome::skipped ? "skipped" : "imported",
                     step.current.c_str(), step.message.c_str());
      }
    };
    settings.gplvm_progress = [&](int done, int total, double elapsed_s) {
      if (args->quiet) return;
      if (tty) {
        const double per_model = done > 0 ? elapsed_s / done : 0;
        std::fprintf(stderr, "\r\033[KGP-LVM %d/%d behaviours  %.1f ms each  ETA %s", done, total,
                     1000.0 * per_model, format_eta(per_model * (total - done)).c_str());
        std::fflush(stderr);
      } else {
        std::fprintf(stderr, "[GP-LVM %d/%d] %.1f s\n", done, total, elapsed_s);
      }
    };
    settings.waiting = [&] {
      std::fprintf(stderr, "puppetsearch: another import of %s is running; waiting for it to finish\n",
                   settings.db.string().c_str());
    };
    auto result = run_import(settings, progress);
    if (tty) std::fprintf(stderr, "\n");
    if (!result) return report(result.error());
    if (!args->query_skeleton.empty()) {
      auto index = Index::open(settings.db, true);
      if (!index) return report(index.error());
      if (auto set = index->set_query_skeleton(args->query_skeleton); !set) return report(set.error());
    }
    // The precomputed query file (app/query_file.hpp), so that queries map it rather
    // than rebuild every behaviour's model from the rows; an empty index has none.
    {
      auto index = Index::open(settings.db, true);
      if (!index) return report(index.error());
      if (auto token = index->ensure_content_token(); !token) return report(token.error());
      auto loaded = load_index(*index, RetrievalSettings{});
      if (!loaded && loaded.error().kind != ErrorKind::usage) return report(loaded.error());
    }
    std::fprintf(stderr,
                 "import: %d files: %d imported (%d behaviours, %lld frames), %d unchanged, "
                 "%d failed, in %.1f s\n",
                 result->files, result->imported, result->behaviors,
                 static_cast<long long>(result->frames), result->skipped, result->failed,
                 result->seconds);
    if (result->redescribed > 0) {
      std::fprintf(stderr, "import: descriptions changed for %d clips already in the index\n", result->redescribed);
    }
    if (settings.gplvm) {
      std::fprintf(stderr, "import: %d GP-LVM models trained in %.1f s\n", result->gplvm_trained,
                   result->gplvm_seconds);
    }
    if (result->failed > 0) return exit_code(result->errors.front().kind);
    return 0;
  };
}

}  // namespace ps::cli
