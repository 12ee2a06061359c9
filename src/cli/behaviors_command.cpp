// `puppetsearch behaviors` and `puppetsearch stats`: what the index holds.
#include <cstdio>
#include <map>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "app/query_json.hpp"
#include "index/index.hpp"
#include "core/json_text.hpp"

namespace ps::cli {

namespace {

struct ListArgs {
  std::string db;
  bool json = false;
};

}  // namespace

Run add_behaviors_command(CLI::App& app) {
  auto args = std::make_shared<ListArgs>();
  auto* command = app.add_subcommand("behaviors", "List the behaviours in the index");
  command->add_option("--db", args->db, "index file")->required();
  command->add_flag("--json", args->json,
                    "print a JSON array of {id, clip, start_frame, end_frame, fps, duration_s, "
                    "description}; frames are 0-based source frames, end exclusive");
  return [args] {
    auto index = Index::open(args->db, false);
    if (!index) return report(index.error());
    auto behaviors = index->behaviors();
    if (!behaviors) return report(behaviors.error());
    if (args->json) {
      nlohmann::json out = nlohmann::json::array();
      for (const auto& b : *behaviors) out.push_back(behavior_json(b));
      std::printf("%s\n", json_text(out, 2).c_str());
      return 0;
    }
    std::printf("%6s  %-28s %13s %9s %9s %7s  %s\n", "id", "clip", "frames", "start_s", "end_s",
                "len_s", "description");
    for (const auto& b : *behaviors) {
      const std::string name = std::filesystem::path(b.clip).filename().string();
      const std::string frames = fmt::format("{}-{}", b.start_frame, b.end_frame);
      std::printf("%6lld  %-28s %13s %9.2f %9.2f %7.2f  %s\n", static_cast<long long>(b.id),
                  name.c_str(), frames.c_str(), b.start_frame / b.fps, b.end_frame / b.fps,
                  b.duration_s(), b.description.c_str());
    }
    return 0;
  };
}

Run add_stats_command(CLI::App& app) {
  auto args = std::make_shared<ListArgs>();
  auto* command = app.add_subcommand("stats", "Summarise the index: clips, behaviours, hours, size");
  command->add_option("--db", args->db, "index file")->required();
  command->add_flag("--json", args->json, "print JSON");
  return [args] {
    auto index = Index::open(args->db, false);
    if (!index) return report(index.error());
    auto stats = index->stats();
    if (!stats) return report(stats.error());
    const double per_clip = stats->clips > 0 ? static_cast<double>(stats->behaviors) / stats->clips : 0;
    if (args->json) {
      const nlohmann::json out{{"clips", stats->clips},
                               {"behaviors", stats->behaviors},
                               {"hours", stats->seconds / 3600.0},
                               {"behaviors_per_clip", per_clip},
                               {"feature_bytes", stats->feature_bytes},
                               {"file_bytes", stats->file_bytes}};
      std::printf("%s\n", json_text(out, 2).c_str());
      return 0;
    }
    std::printf("clips               %d\n", stats->clips);
    std::printf("behaviours          %d (%.1f per clip, one per %.1f s)\n", stats->behaviors,
                per_clip, stats->behaviors > 0 ? stats->seconds / stats->behaviors : 0.0);
    std::printf("duration            %.3f h (%.1f s)\n", stats->seconds / 3600.0, stats->seconds);
    std::printf("index size          %.2f MB (features %.2f MB, at %.6g Hz)\n",
                static_cast<double>(stats->file_bytes) / 1e6, static_cast<double>(stats->feature_bytes) / 1e6, index->feature_fps());
    return 0;
  };
}

}  // namespace ps::cli
