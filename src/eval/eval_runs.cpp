// The report of several eval runs, one per puppeteer and level (eval --every-puppeteer).
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/json_text.hpp"
#include "eval/evaluation.hpp"

namespace ps {

std::string eval_runs_markdown(const std::vector<EvalReport>& reports) {
  std::string out = "# Retrieval with simulated puppeteers\n\n";
  if (reports.empty()) return out;
  out += "Mean rank / top 10 of every configuration, per puppeteer and level:\n\n| method | limbs |";
  std::string rule = "|---|---|";
  for (const auto& r : reports) {
    out += fmt::format(" {} ({} targets) |", r.puppeteer, r.targets.size());
    rule += "---:|";
  }
  out += "\n" + rule + "\n";
  const auto& first = reports.front().configs;
  for (std::size_t c = 0; c < first.size(); ++c) {
    out += fmt::format("| {}{} | {} |", first[c].config.method, first[c].config.jvh ? " + Jvh" : "",
                       first[c].config.auto_limbs ? "auto" : "all");
    for (const auto& r : reports) {
      if (c < r.configs.size()) out += fmt::format(" {:.2f} / {:.0f}% |", r.configs[c].mean_rank, 100 * r.configs[c].top10);
    }
    out += "\n";
  }
  for (const auto& r : reports) {
    // Each run's own report, its title one level down.
    out += "\n#" + eval_markdown(r);
  }
  return out;
}

std::string eval_runs_json(const std::vector<EvalReport>& reports) {
  nlohmann::json out;
  auto& runs = out["runs"] = nlohmann::json::array();
  for (const auto& r : reports) runs.push_back(nlohmann::json::parse(eval_json(r)));
  return json_text(out, 2) + "\n";
}

}  // namespace ps
