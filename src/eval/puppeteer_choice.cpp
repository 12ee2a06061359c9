#include "eval/puppeteer_choice.hpp"

#include <fmt/format.h>

namespace ps {

std::string_view puppeteer_name(PuppeteerKind kind) { return kind == PuppeteerKind::angles ? "angles" : "effectors"; }

std::string PuppeteerChoice::label() const {
  return std::string(puppeteer_name(kind)) + (level ? " " + std::string(level_name(*level)) : "");
}

Status PuppeteerChoice::validate() const {
  if (kind == PuppeteerKind::effectors) return effectors.validate();
  if (level == PuppeteerLevel::loose) {
    return make_error(ErrorKind::usage, "the angles puppeteer keeps the target's order: level loose needs the effectors puppeteer");
  }
  return angles.validate();
}

PuppeteerSettings angles_level(PuppeteerLevel level) {
  PuppeteerSettings s;
  if (level == PuppeteerLevel::careful) {
    s.partial_probability = 0;
  } else {
    // Fewer limbs, less range, larger errors and timing, but the same model.
    s.partial_probability = 1;
    s.amplitude_min = 0.5, s.amplitude_max = 0.95;
    s.bend_error = 0.35;
    s.calibration_offset_deg = 7, s.calibration_gain = 0.08;
    s.time_scale_min = 0.6, s.time_scale_max = 1.6;
    s.max_trim = 0.15;
  }
  return s;
}

Expected<PuppeteerChoice> choose_puppeteer(std::string_view name, std::string_view level,
                                           std::optional<double> partial) {
  PuppeteerChoice choice;
  if (name == "effectors") {
    choice.kind = PuppeteerKind::effectors;
  } else if (name != "angles") {
    return make_error(ErrorKind::usage, "unknown puppeteer '{}' (angles or effectors)", name);
  }
  if (!level.empty()) {
    for (int l = 0; l < kPuppeteerLevelCount; ++l) {
      if (level_name(static_cast<PuppeteerLevel>(l)) == level) choice.level = static_cast<PuppeteerLevel>(l);
    }
    if (!choice.level) return make_error(ErrorKind::usage, "unknown puppeteer level '{}' (careful, novice or loose)", level);
  }
  if (partial && (choice.kind == PuppeteerKind::effectors || choice.level)) {
    return make_error(ErrorKind::usage, "--partial is for the angles puppeteer without a level (a level sets it)");
  }
  if (choice.kind == PuppeteerKind::effectors) {
    choice.effectors = EffectorPuppeteerSettings::for_level(choice.level.value_or(PuppeteerLevel::careful));
    if (!choice.level) choice.level = PuppeteerLevel::careful;
  } else if (choice.level && *choice.level != PuppeteerLevel::loose) {
    choice.angles = angles_level(*choice.level);
  } else if (partial) {
    choice.angles.partial_probability = *partial;
  }
  if (auto valid = choice.validate(); !valid) return valid.take_error();
  return choice;
}

}  // namespace ps
