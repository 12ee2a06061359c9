#include "app/descriptions.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>

#include "core/file.hpp"
#include "core/text.hpp"
#include "io/assimp_reader.hpp"

namespace ps {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::optional<double> seconds(std::string_view s) {
  s = trim(s);
  if (!s.empty() && s.back() == 's') s = trim(s.substr(0, s.size() - 1));
  double value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

// "FROM-TO" (an en dash too), in seconds; nullopt when the column is not of that shape,
// so that a trial's description such as "walk - turn" stays a description.
std::optional<std::pair<double, double>> span_of(std::string_view column) {
  std::size_t dash = column.find('-', 1);
  std::size_t width = 1;
  if (const std::size_t en = column.find("\xE2\x80\x93"); en != std::string_view::npos && en < dash) {
    dash = en;
    width = 3;
  }
  if (dash == std::string_view::npos) return std::nullopt;
  const auto from = seconds(column.substr(0, dash));
  const auto to = seconds(column.substr(dash + width));
  if (!from || !to) return std::nullopt;
  return std::pair{*from, *to};
}

std::string trial_key(const std::string& stored_path, bool with_animation) {
  const AnimationAddress address = split_animation_address(stored_path);
  std::string key = address.file.stem().string();
  if (with_animation && address.animation) key += "#" + std::to_string(*address.animation);
  return key;
}

std::string joined(const std::vector<const SpanDescription*>& chosen) {
  std::vector<const SpanDescription*> sorted = chosen;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const SpanDescription* a, const SpanDescription* b) { return a->from_s < b->from_s; });
  std::string out;
  std::vector<std::string_view> seen;
  for (const SpanDescription* span : sorted) {
    if (std::find(seen.begin(), seen.end(), span->text) != seen.end()) continue;
    seen.push_back(span->text);
    if (!out.empty()) out += ", ";
    out += span->text;
  }
  return out;
}

}  // namespace

Expected<Descriptions> read_descriptions(const std::filesystem::path& path) {
  auto text = read_file(path, 64u << 20);
  if (!text) return text.take_error();
  return parse_descriptions(*text, path.string());
}

Expected<Descriptions> parse_descriptions(std::string_view text, const std::string& file_name) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte-order mark
  Descriptions out;
  TextScanner scanner(text, file_name);
  while (scanner.next_line()) {
    const std::string_view line = scanner.line();
    // Rejected rather than guessed at (Latin-1?): the text is stored and printed as JSON.
    if (const std::size_t bad = invalid_utf8_at(line); bad != std::string_view::npos) {
      return input_error(file_name, scanner.line_number(), static_cast<int>(bad) + 1,
                         "byte 0x{:02X} is not UTF-8 (save the file as UTF-8)",
                         static_cast<unsigned char>(line[bad]));
    }
    const auto control = std::find_if(line.begin(), line.end(), [](char c) {
      return static_cast<unsigned char>(c) < 0x20 && c != '\t';
    });
    if (control != line.end()) {
      return input_error(file_name, scanner.line_number(), static_cast<int>(control - line.begin()) + 1,
                         "control byte 0x{:02X} in a description file",
                         static_cast<unsigned char>(*control));
    }
    if (line.empty() || line.front() == '#') continue;
    const auto tab = line.find('\t');
    if (tab == std::string_view::npos || tab == 0) {
      return scanner.error_here("expected 'trial<TAB>description' or 'trial<TAB>FROM-TO<TAB>description'");
    }
    const std::string trial(line.substr(0, tab));
    if (scanner.line_number() == 1 && trial == "trial") continue;  // header
    const std::string_view rest = line.substr(tab + 1);
    const std::size_t second_tab = rest.find('\t');
    const std::string_view second = rest.substr(0, second_tab);
    const int second_column = static_cast<int>(tab) + 2;
    if (const auto span = span_of(second); span && second_tab != std::string_view::npos) {
      if (span->first < 0 || span->second <= span->first) {
        return input_error(file_name, scanner.line_number(), second_column,
                           "the span {:g}-{:g} s must start at 0 or later and end after it", span->first,
                           span->second);
      }
      // The third column only: a fourth (a note, as for trial lines) is ignored, so no tab
      // reaches the stored label.
      const std::string_view third = rest.substr(second_tab + 1);
      const std::string_view label = trim(third.substr(0, third.find('\t')));
      if (label.empty()) {
        return input_error(file_name, scanner.line_number(), second_column + static_cast<int>(second_tab) + 1,
                           "the span {:g}-{:g} s has no description", span->first, span->second);
      }
      out.spans[trial].push_back({span->first, span->second, std::string(label)});
      continue;
    }
    out.trials[trial] = std::string(second);  // a third column (subject text) is ignored
  }
  return out;
}

ClipDescription describe_clip(const Descriptions& descriptions, const std::string& stored_path,
                              std::span<const std::pair<double, double>> behavior_spans_s) {
  ClipDescription out;
  const std::string own = trial_key(stored_path, true);
  const std::string& key = descriptions.covers(own) ? own : trial_key(stored_path, false);
  const auto trial = descriptions.trials.find(key);
  const auto spans = descriptions.spans.find(key);
  out.found = trial != descriptions.trials.end() || spans != descriptions.spans.end();
  if (!out.found) return out;
  if (trial != descriptions.trials.end()) {
    out.clip = trial->second;
  } else {
    std::vector<const SpanDescription*> all;
    for (const SpanDescription& span : spans->second) all.push_back(&span);
    out.clip = joined(all);
  }
  for (const auto& [start, end] : behavior_spans_s) {
    std::vector<const SpanDescription*> chosen;
    const SpanDescription* most = nullptr;
    double most_overlap = 0;
    if (spans != descriptions.spans.end()) {
      for (const SpanDescription& span : spans->second) {
        const double overlap = std::min(end, span.to_s) - std::max(start, span.from_s);
        if (overlap <= 0) continue;
        if (overlap >= 0.25 * (end - start) || overlap >= 0.5 * (span.to_s - span.from_s)) chosen.push_back(&span);
        if (overlap > most_overlap) most_overlap = overlap, most = &span;
      }
    }
    if (chosen.empty() && most != nullptr) chosen.push_back(most);
    out.behaviors.push_back(chosen.empty() ? out.clip : joined(chosen));
  }
  return out;
}

std::string take_description(std::string_view take_name) {
  if (const std::size_t bar = take_name.rfind('|'); bar != std::string_view::npos) take_name.remove_prefix(bar + 1);
  take_name = trim(take_name);
  std::string plain;
  for (const char c : take_name) {
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '.') plain += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  while (!plain.empty() && plain.back() == '.') plain.pop_back();  // "Action.001"
  static constexpr std::string_view defaults[] = {"", "take", "defaulttake", "mixamo.com", "action", "animation",
                                                  "anim", "unrealtake", "scene", "clip"};
  if (std::find(std::begin(defaults), std::end(defaults), plain) != std::end(defaults)) return {};
  std::string out;
  for (const char c : take_name) out += static_cast<unsigned char>(c) < 0x20 ? ' ' : c;
  return out;
}

}  // namespace ps
