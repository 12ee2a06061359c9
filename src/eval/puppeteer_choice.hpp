// Which simulated puppeteer performs an evaluation's targets, and at which level:
// "angles" (puppeteer.hpp, from the target's joint angles; without a level its
// mixed default, half the takes with one or two limbs) or "effectors"
// (effector_puppeteer.hpp, from its hands' and feet's positions). Levels: careful
// (every limb), novice (one or two limbs, smaller range, larger errors) and, for the
// effector puppeteer only, loose (careful, with a part repeated, skipped or the
// halves swapped in every take).
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "eval/effector_puppeteer.hpp"
#include "eval/puppeteer.hpp"

namespace ps {

enum class PuppeteerKind : int { angles = 0, effectors };
std::string_view puppeteer_name(PuppeteerKind kind);

struct PuppeteerChoice {
  PuppeteerKind kind = PuppeteerKind::angles;
  std::optional<PuppeteerLevel> level;  // none: the puppeteer's default
  PuppeteerSettings angles;             // for kind == angles
  EffectorPuppeteerSettings effectors;  // for kind == effectors

  // "angles", "effectors novice", ...
  std::string label() const;
  Status validate() const;
};

// The settings for a puppeteer name and a level name ("" for the default). An
// unknown name, or loose order for the angles puppeteer, is a usage error.
// `partial` overrides the angles puppeteer's partial_probability; with a level or
// the effectors puppeteer it is a usage error.
Expected<PuppeteerChoice> choose_puppeteer(std::string_view name, std::string_view level,
                                           std::optional<double> partial = std::nullopt);

// The angles puppeteer's settings at a level (loose is not one of its levels).
PuppeteerSettings angles_level(PuppeteerLevel level);

}  // namespace ps
