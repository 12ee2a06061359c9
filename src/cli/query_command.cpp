// `puppetsearch query`: rank the index's behaviours against a puppet take or an
// example clip.
#include <climits>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "app/query.hpp"
#include "app/query_json.hpp"
#include "cli/commands.hpp"
#include "cli/device_live.hpp"
#include "retrieval/settings.hpp"
#include "core/json_text.hpp"

namespace ps::cli {

namespace {

struct QueryArgs {
  std::string db;
  std::string take;
  std::string example;
  std::string range;
  bool json = false;
  QuerySettings settings;
  std::string limbs = "auto";  // --limbs, parsed into settings.limbs
  InputOptions input;
  RecordSettings live;  // --device: record one performance and query it
  std::string save;     // --save: keep that performance as a take file
};

}  // namespace

Run add_query_command(CLI::App& app) {
  auto args = std::make_shared<QueryArgs>();
  auto* command = app.add_subcommand(
      "query", "Rank the index's behaviours against a puppet take (*.take.csv) or an example clip");
  command->add_option("--db", args->db, "index file")->required();
  auto* take = command->add_option("--take", args->take, "puppet take file (*.take.csv)");
  auto* example = command->add_option("--example", args->example,
                                      "a motion clip (.bvh, .amc) to use as the query");
  take->excludes(example);
  auto* device = command->add_option("--device", args->live.device,
                                     "record one performance from the puppet on this serial port and "
                                     "query it (with --calib; Enter to start and stop, or --auto)");
  device->excludes(take)->excludes(example);
  command->add_option("--calib", args->live.calib, "with --device: the calibration file");
  command->add_flag("--stage", args->live.stage, "with --device: hold the orientation upright");
  command->add_flag("--auto", args->live.automatic,
                    "with --device: start when the puppet moves, stop after a second of stillness");
  command->add_option("--save", args->save, "with --device: also write the performance to this take file");
  command->add_option("--range", args->range,
                      "with --example: frames START:END of the clip, 0-based, END exclusive");
  auto& s = args->settings;
  std::string methods;
  for (const auto name : metric_names()) methods += (methods.empty() ? "" : ", ") + std::string(name);
  command->add_option("--method", s.method, "retrieval metric: " + methods)->capture_default_str();
  command->add_flag_callback("--no-jvh", [&s] { s.jvh = false; },
                             "rank by the metric alone, without the joint velocity histogram "
                             "(by default the two are combined, eq. 9-11)");
  // Ranges are checked by QuerySettings::validate, as for the web API.
  command->add_option("--top", s.top, fmt::format("how many matches to show (1 to {})", kMaxTop))
      ->capture_default_str();
  command->add_option("--limbs", args->limbs,
                      "weight limbs: auto (by how much each moved; the default), all (equally), or a "
                      "list such as left_arm,right_arm (others count 10%)")->capture_default_str();
  command->add_flag("--exact", s.retrieval.exact, "DSPM over every frame instead of K samples");
  command->add_option("--samples", s.retrieval.samples, "DSPM: frames K drawn from each side")
      ->capture_default_str();
  command->add_option("--dims", s.retrieval.subspace_dims,
                      fmt::format("PCA subspace dimensions M' (at most {}, what the index stores)",
                                  kPcaComponentsStored))
      ->capture_default_str();
  command->add_option("--seed", s.retrieval.seed,
                      fmt::format("seed of DSPM's K-frame draws (default {:#x}, fixed so that the same "
                                  "query gives the same ranking)",
                                  s.retrieval.seed));
  add_candidates_option(*command, s.candidates);
  command->add_option("--fusion-weight", s.retrieval.fusion_move_weight,
                      "fuse-dtw-msm, fuse-dspm-msm: the movement measure's (MSM's) weight against the pose "
                      "measure's, in (0, 100]")
      ->capture_default_str();
  command->add_option("-j,--threads", s.threads,
                      "threads for retargeting onto the skeleton groups and for ranking (default: this "
                      "machine's cores, at most 8; results do not depend on it)")->capture_default_str();
  command->add_flag("--one-skeleton", s.one_skeleton,
                    "with --take or --device: retarget the take onto the index's query skeleton only, "
                    "instead of onto each group of like-proportioned skeletons (each behaviour then "
                    "compared with the take on its own group's skeleton)");
  command->add_flag("--json", args->json,
                    "print a JSON array, best first, of {rank, id, score, distance, clip, stem, format, "
                    "start_frame, end_frame, fps, duration_s, description, quality, mean_error_m, limbs}; "
                    "quality (0-100, 50 at about 10 cm of mean joint error) is the table's match column");
  add_input_options(*command, args->input);

  return [args] {
    const bool live = !args->live.device.empty();
    if (live && args->live.calib.empty()) {
      return report(make_error(ErrorKind::usage, "--device needs --calib FILE"));
    }
    if (args->take.empty() == args->example.empty() && !live) {
      return report(make_error(ErrorKind::usage,
                               "give exactly one of --take FILE, --example FILE or --device PORT"));
    }
    if (!args->range.empty() && args->example.empty()) {
      return report(make_error(ErrorKind::usage, "--range goes with --example"));
    }
    if (args->settings.one_skeleton && !args->example.empty()) {
      return report(make_error(ErrorKind::usage,
                               "--one-skeleton goes with --take or --device (an example clip keeps its own skeleton)"));
    }
    auto limbs = LimbChoice::parse(args->limbs);
    if (!limbs) return report(limbs.error());
    args->settings.limbs = std::move(*limbs);
    if (auto valid = args->settings.validate(); !valid) return report(valid.error());
    JointMapping mapping;
    auto mapped = args->input.load_mapping(mapping);
    if (!mapped) return report(mapped.error());
    const JointMapping* mapping_ptr = *mapped;
    auto index = Index::open(args->db, false);
    if (!index) return report(index.error());
    auto loaded = load_index(*index, args->settings.retrieval, load_options_for(args->settings.candidates));
    if (!loaded) return report(loaded.error());

    Expected<std::vector<QueryHit>> hits = make_error(ErrorKind::internal, "no query ran");
    // The query's own features, for each hit's match quality (explained_hits_json).
    std::optional<FeatureMatrix> performance;
    if (live || !args->take.empty()) {
      std::optional<Take> recorded;
      if (live) {
        auto performed = record_performance(args->live);
        if (!performed) return report(performed.error());
        if (!args->save.empty()) {
          if (auto written = write_take(*performed, args->save); !written) return report(written.error());
        }
        recorded = std::move(*performed);
      } else {
        // No query skeleton is the first problem, before the file's own.
        if (auto skeleton = loaded->take_skeleton(); !skeleton) return report(skeleton.error());
        auto read = read_take(resolve_input(args->take));
        if (!read) return report(read.error());
        recorded = std::move(*read);
      }
      FeatureMatrix features;
      hits = run_take_query(*loaded, *recorded, args->settings, &features);  // from memory
      if (hits && features.rows() > 0) performance = std::move(features);
    } else {
      std::optional<std::pair<int, int>> range;
      if (!args->range.empty()) {
        auto parsed = parse_frame_range(args->range, INT_MAX);  // checked against the clip's frames
        if (!parsed) return report(parsed.error());
        range = *parsed;
      }
      auto features = example_features(*loaded, resolve_input(args->example), range,
                                       args->input.read_options(), mapping_ptr);
      if (!features) return report(features.error());
      hits = run_query(*loaded, *features, args->settings);
      performance = std::move(*features);
    }
    if (!hits) return report(hits.error());
    const nlohmann::json explained = explained_hits_json(*loaded, performance ? &*performance : nullptr, *hits,
                                                         args->settings.threads);

    if (args->json) {
      std::printf("%s\n", json_text(explained, 2).c_str());
      return 0;
    }
    std::printf("%4s  %6s  %9s  %5s  %-24s %13s %8s %8s  %s\n", "rank", "id", "score", "match", "clip", "frames",
                "start_s", "end_s", "description");
    for (std::size_t h = 0; h < hits->size(); ++h) {
      const QueryHit& hit = (*hits)[h];
      const auto& b = hit.behavior;
      const std::string frames = fmt::format("{}-{}", b.start_frame, b.end_frame);
      const auto quality = explained[h].find("quality");
      const std::string match = quality != explained[h].end() ? fmt::format("{}%", quality->get<int>()) : "-";
      // A score that rounds to zero prints as 0.0000, not -0.0000 (a perfect match's
      // -distance, or Sim^2 - 1 a rounding below 0).
      const double score = std::abs(hit.match.score) < 5e-5 ? 0.0 : hit.match.score;
      std::printf("%4d  %6lld  %9.4f  %5s  %-24s %13s %8.2f %8.2f  %s\n", hit.rank,
                  static_cast<long long>(b.id), score, match.c_str(),
                  std::filesystem::path(b.clip).filename().string().c_str(), frames.c_str(),
                  b.start_frame / b.fps, b.end_frame / b.fps, b.description.c_str());
    }
    return 0;
  };
}

}  // namespace ps::cli
