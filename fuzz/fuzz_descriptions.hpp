// What one fuzz input goes through for description files (import --descriptions),
// shared by the libFuzzer target (fuzz/fuzz_descriptions.cpp) and the regression test
// (tests/app/fuzz_descriptions_test.cpp). The contract: an error names the file, a
// line and the problem; what parses is UTF-8 without control bytes (it is stored in
// the index and printed as JSON), with non-empty trial names free of tabs and spans that run forwards.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/descriptions.hpp"
#include "core/text.hpp"

namespace ps::fuzz {

inline std::vector<std::string> run_descriptions(std::string_view text) {
  std::vector<std::string> problems;
  auto read = parse_descriptions(text, "fuzz.tsv");
  if (!read) {
    const Error& e = read.error();
    if (e.message.empty()) problems.emplace_back("parse_descriptions: error with an empty message");
    if (e.file.empty() || e.line < 1) problems.push_back("parse_descriptions: error without a line: " + e.describe());
    return problems;
  }
  const auto clean = [](const std::string& s) {
    if (invalid_utf8_at(s) != std::string_view::npos) return false;
    for (const char c : s) {
      if (static_cast<unsigned char>(c) < 0x20) return false;
    }
    return true;
  };
  std::vector<std::pair<std::string, std::string>> texts(read->trials.begin(), read->trials.end());
  for (const auto& [trial, spans] : read->spans) {
    for (const SpanDescription& span : spans) {
      if (!(span.from_s >= 0 && span.to_s > span.from_s)) problems.push_back("parse_descriptions kept a span that does not run forwards");
      texts.emplace_back(trial, span.text);
    }
  }
  for (const auto& [trial, description] : texts) {
    if (trial.empty() || !clean(trial) || !clean(description)) {
      problems.push_back("parse_descriptions kept a trial or description that is not clean UTF-8");
      continue;
    }
    // What used to abort: the text as JSON, strictly (dump throws on bad UTF-8).
    try {
      (void)nlohmann::json{{"trial", trial}, {"description", description}}.dump();
    } catch (const nlohmann::json::exception& e) {
      problems.push_back(std::string("description does not dump as JSON: ") + e.what());
    }
  }
  return problems;
}

}  // namespace ps::fuzz
