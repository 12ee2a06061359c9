// `puppetsearch bench`: the median time per query of every method over an index
// (grown to --behaviors with perturbed copies), beside the paper's Tables 3 and 4 and
// the straightforward Eigen implementation timed in the same run.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>

#include "app/query_file.hpp"
#include "cli/commands.hpp"
#include "eval/measure.hpp"
#include "eval/bench_run.hpp"
#include "eval/puppeteer.hpp"
#include "io/motion_file.hpp"

namespace ps::cli {

namespace {

struct BenchArgs {
  std::string db;
  std::vector<std::string> takes;
  bool json = false;
  bool no_baseline = false;
  BenchSettings settings;
  InputOptions input;
};

// Takes performed by the simulated puppeteer from a spread of the index's
// behaviours, written into `dir`.
Expected<std::vector<std::filesystem::path>> make_takes(const LoadedIndex& index, const std::filesystem::path& dir,
                                                        int count, std::uint64_t seed, const ReadOptions& read) {
  std::vector<std::filesystem::path> takes;
  const int size = static_cast<int>(index.behaviors.size());
  for (int i = 0; i < count && i < size; ++i) {
    const BehaviorEntry& b = index.behaviors[static_cast<std::size_t>(i * size / std::min(count, size))];
    auto clip = read_motion(b.clip, read);
    if (!clip) return clip.take_error();
    auto part = slice(*clip, b.start_frame, b.end_frame);
    if (!part) return part.take_error();
    auto performed = perform(*part, PuppeteerSettings{}, behaviour_seed(seed, i));
    if (!performed) return performed.take_error();
    const auto path = dir / fmt::format("query{}.take.csv", i);
    if (auto written = write_take(performed->take, path); !written) return written.take_error();
    takes.push_back(path);
  }
  return takes;
}

}  // namespace

Run add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  auto* command = app.add_subcommand(
      "bench",
      "Time the whole query path (take file to ranked top 10) for every method, with and without "
      "Jvh, on 1 and 2 threads, beside a plain Eigen implementation and the paper's Tables 3 and 4");
  command->add_option("--db", args->db, "index file")->required();
  command->add_option("--behaviors", args->settings.behaviors,
                      "grow the index with perturbed copies of its behaviours to this many (0 = as it is)")
      ->capture_default_str()->check(CLI::Range(0, 10000000));
  command->add_option("--take", args->takes,
                      "take files to query with (default: one per query, 5 to 20, performed by the simulated puppeteer)");
  command->add_option("--queries", args->settings.queries, "timed queries per row")
      ->capture_default_str()->check(CLI::Range(1, 100000));
  command->add_option("--threads", args->settings.threads, "thread counts to time, e.g. 1,2")
      ->delimiter(',')->capture_default_str();
  command->add_option("--methods", args->settings.methods,
                      "comma-separated metrics to time, e.g. msm,dspm-pca (default: every one the index can answer)")
      ->delimiter(',');
  command->add_flag("--no-baseline", args->no_baseline, "skip the plain Eigen implementation");
  command->add_flag("--load", args->settings.loaded,
                    "also time every thread count beside a busy process pinned to each other core "
                    "(started and stopped by bench, at most 2 minutes each): rows marked 'N busy'");
  command->add_flag("--startup", args->settings.startup,
                    "also time start-up: loading the index from its rows and from its query file, and opening a "
                    "query file of the (grown) set with its first and later queries and resident memory");
  command->add_option("--candidates", args->settings.candidate_counts,
                      "also time each method ranking only this many candidates from the nearest-neighbour stage "
                      "(comma-separated; 0 = the default count for the set's size), with the recall of the "
                      "exhaustive top 10")
      ->delimiter(',')->check(CLI::Range(0, 10000000));
  command->add_option("--candidate-dims", args->settings.candidate.dims, "dimensions of the candidate embedding")
      ->capture_default_str();
  command->add_option("--candidate-frames", args->settings.candidate.frames,
                      "frames of each behaviour in the candidate embedding")
      ->capture_default_str();
  command->add_option("--seed", args->settings.seed, "seed of the copies and the takes")->capture_default_str();
  command->add_flag("--json", args->json,
                    "print a JSON array of rows: {row: \"ranking\", method, jvh, exact, threads, behaviors, busy_processes, median_ms, "
                    "rank_median_ms, rank_speedup, baseline_median_ms, candidates, recall, graph_recall}; with --startup also {row: \"load\", from, behaviors, ms, "
                    "resident_mb} and {row: \"open\", method, pages, behaviors, file_mb, open_ms, first_query_ms, "
                    "open_plus_first_ms, warm_query_ms, resident_mb: {open, first, warm}}");
  add_input_options(*command, args->input);

  return [args] {
    args->settings.baseline = !args->no_baseline;
    if (auto valid = args->settings.candidate.validate(); !valid) return report(valid.error());
    auto index = Index::open(args->db, false);
    if (!index) return report(index.error());
    auto loaded = load_index(*index, args->settings.retrieval);
    if (!loaded) return report(loaded.error());
    // Whole loads, each from cold files, as a new process would find them.
    std::optional<double> load_rows_ms, load_file_ms;
    double load_rows_rss = 0, load_file_rss = 0;
    if (args->settings.startup) {
      for (const bool use_file : {false, true}) {
        for (const std::filesystem::path& file : {std::filesystem::path(args->db), query_file_path(args->db)}) static_cast<void>(drop_cached_pages(file));
        const double rss = resident_mb();
        const auto start = std::chrono::steady_clock::now();
        auto reopened = Index::open(args->db, false);
        if (!reopened) return report(reopened.error());
        auto timed = load_index(*reopened, args->settings.retrieval, LoadOptions{use_file});
        if (!timed) return report(timed.error());
        const double ms = ms_since(start);
        if (!use_file) {
          load_rows_ms = ms;
          load_rows_rss = resident_mb() - rss;
        } else if (timed->from_query_file) {
          load_file_ms = ms;
          load_file_rss = resident_mb() - rss;
        }
      }
    }
    std::vector<std::filesystem::path> takes(args->takes.begin(), args->takes.end());
    std::filesystem::path scratch;
    if (takes.empty()) {
      scratch = std::filesystem::temp_directory_path() / fmt::format("puppetsearch-bench-{}", ::getpid());
      std::error_code ec;
      std::filesystem::create_directories(scratch, ec);
      if (ec) return report(file_error(ErrorKind::io, scratch.string(), "{}", "cannot create a scratch folder: " + ec.message()));
      // One take per query, from 5 to 20: recall over the candidate stage is measured on
      // as many different takes as there are queries.
      const int count = std::clamp(args->settings.queries, 5, 20);
      auto made = make_takes(*loaded, scratch, count, args->settings.seed, args->input.read_options());
      if (!made) {
        std::filesystem::remove_all(scratch, ec);
        return report(made.error());
      }
      takes = std::move(*made);
    }
    const bool terminal = ::isatty(STDERR_FILENO) != 0;
    auto progress = [terminal](int done, int total) {
      std::fprintf(stderr, terminal ? "\rbench: %d of %d methods timed" : "bench: %d of %d methods timed\n", done, total);
      if (terminal && done == total) std::fprintf(stderr, "\n");
    };
    auto result = run_bench(*loaded, takes, args->settings, progress);
    if (!scratch.empty()) {
      std::error_code ec;
      std::filesystem::remove_all(scratch, ec);
    }
    if (!result) return report(result.error());
    result->load_rows_ms = load_rows_ms;
    result->load_file_ms = load_file_ms;
    result->load_rows_rss_mb = load_rows_rss;
    result->load_file_rss_mb = load_file_rss;
    result->load_behaviors = loaded->set->size();
    const std::string text = args->json ? bench_json(*result) : bench_table(*result);
    std::fputs(text.c_str(), stdout);
    return 0;
  };
}

}  // namespace ps::cli
