// What one fuzz input goes through for the take file reader, shared by the libFuzzer
// target (fuzz/fuzz_take.cpp) and the regression test
// (tests/puppet/fuzz_take_test.cpp). The contract:
//   - an error names the file and says what is wrong;
//   - a take that parses passes validate_take, writes with format_take and reads back
//     with the same times (exactly: shortest round-trip numbers);
//   - resampling it to 30 fps (what retargeting does) succeeds or gives an error, and
//     the frame count follows from its span.
#pragma once

#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "puppet/retarget.hpp"
#include "puppet/take_file.hpp"

namespace ps::fuzz {

inline std::vector<std::string> run_take(std::string_view text) {
  std::vector<std::string> problems;
  auto take = parse_take(text, "fuzz.take.csv");
  if (!take) {
    if (take.error().message.empty()) problems.emplace_back("parse_take: error with an empty message");
    if (take.error().file.empty()) problems.push_back("parse_take: error without a file: " + take.error().message);
    return problems;
  }
  if (auto valid = validate_take(*take); !valid) {
    problems.push_back("parse_take returned a take that fails validate_take: " + valid.error().describe());
    return problems;
  }
  auto again = parse_take(format_take(*take), "again.take.csv");
  if (!again) {
    problems.push_back("format_take output does not parse: " + again.error().describe());
    return problems;
  }
  if (again->times_s != take->times_s) problems.emplace_back("round trip changed the times");
  auto poses = resample_take(*take, 30.0);
  if (!poses) {
    if (poses.error().message.empty()) problems.emplace_back("resample_take: error with an empty message");
  } else {
    const double span = take->times_s.back() - take->times_s.front();
    const double expected = std::floor(span * 30.0) + 1.0;
    if (std::abs(static_cast<double>(poses->size()) - expected) > 1.0) {
      problems.push_back(fmt::format("resample_take: {} poses for {} s at 30 fps", poses->size(), span));
    }
  }
  return problems;
}

}  // namespace ps::fuzz
