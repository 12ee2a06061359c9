// Take files (*.take.csv): a calibrated puppet recording, one PuppetPose per sample
// with its time. The format is fixed by the shared spec puppet-take.md: UTF-8 (a BOM
// is allowed), commas, \n or \r\n, '#' comment lines anywhere, one header line with
// exactly the 19 column names of kTakeColumns, then at least 2 samples with strictly
// increasing times. Quaternions are normalised on reading; a zero one is an error.
//
// Choices the spec leaves open: spaces or tabs around a field are ignored, lines
// that are empty (or only spaces) are skipped like comments, and a take lasts at most
// kMaxTakeSeconds.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "puppet/puppet_model.hpp"

namespace ps {

constexpr int kTakeColumnCount = 19;
// The longest take (last time minus first): longer ones are refused at the sample
// that passes it.
constexpr double kMaxTakeSeconds = 3600.0;
extern const std::array<std::string_view, kTakeColumnCount> kTakeColumns;

// A stretch of a recording with no samples (the device was unplugged, or frames were
// lost): the samples either side are at from_s and to_s.
struct TakeGap {
  double from_s = 0;
  double to_s = 0;
};

struct Take {
  std::vector<double> times_s;     // strictly increasing
  std::vector<PuppetPose> poses;   // one per time
  std::string source;              // file it was read from, for messages
  std::vector<TakeGap> gaps;       // recorder's marks; written as comments, not read back

  int samples() const { return static_cast<int>(times_s.size()); }
};

// Checks what the file format guarantees (sizes agree, at least 2 samples, finite
// strictly increasing times, finite angles, unit quaternions within 1e-6), for takes
// built in code.
Status validate_take(const Take& take);

Expected<Take> parse_take(std::string_view text, const std::string& file_name);
Expected<Take> read_take(const std::filesystem::path& path);

// Header and one line per sample, \n line ends, numbers in shortest round-trip form;
// each gap is a "# gap: ..." comment line before the sample that ends it.
std::string format_take(const Take& take);
Status write_take(const Take& take, const std::filesystem::path& path);

}  // namespace ps
