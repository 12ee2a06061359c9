// The eval report: markdown tables beside the paper's figures, an SVG plot of the
// cumulative rank distributions, and JSON for tools.
#include <algorithm>
#include <array>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "eval/evaluation.hpp"
#include "core/json_text.hpp"

namespace ps {
namespace {

// The paper's small database (932 s, 269 behaviours, protocol 1, five novices):
// Table 2's mean rank of the target, Table 1's share of subjects who saw it in the
// top 10 and top 5 (the "Average" row out of 5 subjects).
struct PaperFigures {
  std::string_view method;
  double mean_rank, top10, top5;
};
constexpr std::array<PaperFigures, 6> kPaper = {{{"dtw", 42.6, 3.5 / 5, 2.4 / 5},
                                                 {"sm-pca", 19.0, 4.4 / 5, 3.7 / 5},
                                                 {"sm-gplvm", 110.8, 1.2 / 5, 0.5 / 5},
                                                 {"msm", 23.3, 4.2 / 5, 3.9 / 5},
                                                 {"dspm-pca", 7.4, 4.8 / 5, 4.4 / 5},
                                                 {"dspm-gplvm", 52.3, 3.4 / 5, 2.3 / 5}}};
// Table 5 (3065 behaviours, protocol 2): top 10 and top 5 shares.
struct PaperLarge {
  std::string_view label;
  double top10, top5;
};
constexpr std::array<PaperLarge, 4> kPaperLarge = {
    {{"msm", 2.2 / 5, 1.4 / 5}, {"msm+jvh", 2.6 / 5, 1.4 / 5}, {"dspm-pca", 3.9 / 5, 3.5 / 5}, {"dspm-pca+jvh", 4.3 / 5, 3.6 / 5}}};

std::string percent(double share) { return fmt::format("{:.0f}%", 100.0 * share); }

const PaperFigures* paper_for(const std::string& method) {
  for (const auto& p : kPaper) {
    if (p.method == method) return &p;
  }
  return nullptr;
}

const ConfigOutcome* best_config(const EvalReport& report) {
  const ConfigOutcome* best = nullptr;
  for (const auto& c : report.configs) {
    if (!best || c.mean_rank < best->mean_rank) best = &c;
  }
  return best;
}

}  // namespace

std::string eval_markdown(const EvalReport& report) {
  std::string out;
  out += fmt::format("# Retrieval with a simulated puppeteer\n\n");
  out += fmt::format("Index `{}`: {} behaviours, {:.0f} s; {} targets performed by the {} puppeteer", report.db,
                     report.behaviours, report.database_s, report.targets.size(), report.puppeteer);
  if (report.twins > 0) out += fmt::format(" ({} have a second copy in the index, which also counts as a hit)", report.twins);
  out += fmt::format(". Take to features: {:.2f} ms per query (median), retargeted onto {} skeleton group{}.\n\n",
                     report.median_features_ms, report.skeleton_groups, report.skeleton_groups == 1 ? "" : "s");
  out += "| method | limbs | mean rank | median rank | top 1 | top 5 | top 10 | ms per query | paper mean rank (Table 2) | paper top 5 / top 10 (Table 1) |\n";
  out += "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& c : report.configs) {
    const PaperFigures* paper = c.config.jvh || c.config.auto_limbs ? nullptr : paper_for(c.config.method);
    std::string paper_large = "";
    for (const auto& p : kPaperLarge) {
      if (!c.config.auto_limbs && p.label == c.config.method + (c.config.jvh ? "+jvh" : "")) {
        paper_large = fmt::format(" (Table 5: {} / {})", percent(p.top5), percent(p.top10));
      }
    }
    out += fmt::format("| {}{} | {} | {:.2f} | {:.0f} | {} | {} | {} | {:.3f} | {} | {}{} |\n", c.config.method,
                       c.config.jvh ? " + Jvh" : "", c.config.auto_limbs ? "auto" : "all", c.mean_rank,
                       c.median_rank, percent(c.top1), percent(c.top5), percent(c.top10), c.median_ms,
                       paper ? fmt::format("{:.1f}", paper->mean_rank) : "",
                       paper ? fmt::format("{} / {}", percent(paper->top5), percent(paper->top10)) : "", paper_large);
  }
  if (const ConfigOutcome* best = best_config(report)) {
    const auto c = static_cast<std::size_t>(best - report.configs.data());
    out += fmt::format("\nBest: **{}**, mean rank {:.2f}, top 10 {}.\n\n", best->config.label(), best->mean_rank,
                       percent(best->top10));
    out += "Its mean rank by how the puppet was held and how much was performed:\n\n";
    out += "| hold | whole body | one or two limbs |\n|---|---:|---:|\n";
    for (int h = 0; h < kPuppetHoldCount; ++h) {
      std::array<double, 2> sum{}, count{};
      for (const auto& t : report.targets) {
        if (static_cast<int>(t.hold) != h) continue;
        const std::size_t partial = t.moved_limbs > 0 ? 1 : 0;
        sum[partial] += t.ranks[c];
        count[partial] += 1;
      }
      auto cell = [&](std::size_t i) {
        return count[i] > 0 ? fmt::format("{:.2f} ({:.0f})", sum[i] / count[i], count[i]) : std::string("-");
      };
      out += fmt::format("| {} | {} | {} |\n", hold_name(static_cast<PuppetHold>(h)), cell(0), cell(1));
    }
    std::map<std::string, std::pair<double, int>> by_format;
    for (const auto& t : report.targets) {
      auto& [sum, count] = by_format[t.format];
      sum += t.ranks[c];
      ++count;
    }
    if (by_format.size() > 1) {
      out += "\nIts mean rank by the target's file format:\n\n| format | mean rank | targets |\n|---|---:|---:|\n";
      for (const auto& [format, value] : by_format) {
        out += fmt::format("| {} | {:.2f} | {} |\n", format, value.first / value.second, value.second);
      }
    }
  }
  if (!report.skipped.empty()) {
    out += fmt::format("\n{} targets could not be performed:\n\n", report.skipped.size());
    for (const auto& s : report.skipped) out += "- " + s + "\n";
  }
  return out;
}

std::string eval_svg(const EvalReport& report) {
  // Share of targets ranked within the top k, k = 1..kMax, one line per configuration:
  // a colour per method, solid with Jvh, dashed without; auto-limb lines thinner.
  constexpr int kMax = 30;
  constexpr double kWidth = 860, kHeight = 460, kLeft = 60, kRight = 330, kTop = 40, kBottom = 50;
  const double plot_w = kWidth - kLeft - kRight, plot_h = kHeight - kTop - kBottom;
  static constexpr std::array<std::string_view, 6> colours = {"#1f77b4", "#d62728", "#2ca02c",
                                                              "#9467bd", "#ff7f0e", "#8c564b"};
  std::map<std::string, std::size_t> colour_of;
  auto x = [&](double k) { return kLeft + plot_w * (k - 1) / (kMax - 1); };
  auto y = [&](double share) { return kTop + plot_h * (1 - share); };
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" "
      "font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      kWidth, kHeight);
  out += fmt::format("<text x=\"{}\" y=\"22\" font-size=\"15\">Share of targets ranked within the top k ({} targets, {} behaviours)</text>\n",
                     kLeft, report.targets.size(), report.behaviours);
  for (int tick = 0; tick <= 10; ++tick) {
    const double share = tick / 10.0;
    out += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#ddd\"/>\n", kLeft, y(share),
                       kLeft + plot_w, y(share));
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{:.0f}%</text>\n", kLeft - 6, y(share) + 4,
                       100 * share);
  }
  for (int k : {1, 5, 10, 15, 20, 25, 30}) {
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", x(k), kTop + plot_h + 18, k);
  }
  out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">rank k</text>\n", kLeft + plot_w / 2,
                     kHeight - 10);
  out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#333\"/>\n", kLeft,
                     kTop, plot_w, plot_h);
  int legend = 0;
  for (std::size_t c = 0; c < report.configs.size(); ++c) {
    const auto& config = report.configs[c].config;
    const auto [it, added] = colour_of.emplace(config.method, colour_of.size());
    const std::string_view colour = colours[it->second % colours.size()];
    std::string points;
    for (int k = 1; k <= kMax; ++k) {
      const auto within = std::count_if(report.targets.begin(), report.targets.end(),
                                        [&](const TargetOutcome& t) { return t.ranks[c] <= k; });
      const double share = static_cast<double>(within) / static_cast<double>(report.targets.size());
      points += fmt::format("{:.1f},{:.1f} ", x(k), y(share));
    }
    const std::string dash = config.jvh ? "" : " stroke-dasharray=\"6 4\"";
    const double width = config.auto_limbs ? 1.0 : 2.2;
    out += fmt::format("<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"{}/>\n", points, colour,
                       width, dash);
    const double ly = kTop + 14.0 * legend++;
    const double lx = kLeft + plot_w + 16;
    out += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" stroke-width=\"{}\"{}/>\n",
                       lx, ly, lx + 28, ly, colour, width, dash);
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\">{} ({:.1f})</text>\n", lx + 34, ly + 4, config.label(),
                       report.configs[c].mean_rank);
  }
  out += "</svg>\n";
  return out;
}

std::string eval_json(const EvalReport& report) {
  nlohmann::json out;
  out["db"] = report.db;
  out["puppeteer"] = report.puppeteer;
  out["behaviors"] = report.behaviours;
  out["database_s"] = report.database_s;
  out["targets"] = report.targets.size();
  out["twins"] = report.twins;
  out["median_features_ms"] = report.median_features_ms;
  out["skeleton_groups"] = report.skeleton_groups;
  out["skipped"] = report.skipped;
  auto& configs = out["configs"] = nlohmann::json::array();
  for (const auto& c : report.configs) {
    configs.push_back({{"method", c.config.method},
                       {"jvh", c.config.jvh},
                       {"limbs", c.config.auto_limbs ? "auto" : "all"},
                       {"mean_rank", c.mean_rank},
                       {"median_rank", c.median_rank},
                       {"top1", c.top1},
                       {"top5", c.top5},
                       {"top10", c.top10},
                       {"median_ms", c.median_ms}});
  }
  // Each target's ranks (in the order of configs), for breakdowns the tables leave out.
  auto& targets = out["outcomes"] = nlohmann::json::array();
  for (const auto& t : report.targets) {
    targets.push_back({{"behaviour_index", t.behaviour},
                       {"hold", hold_name(t.hold)},
                       {"moved_limbs", t.moved_limbs},
                       {"format", t.format},
                       {"ranks", t.ranks}});
  }
  return json_text(out, 2) + "\n";
}

}  // namespace ps
