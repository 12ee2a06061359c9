// Reading, checking and writing take files (*.take.csv), exactly as the spec fixes them.
#include "puppet/take_file.hpp"

#include <algorithm>
#include <cmath>

#include "core/file.hpp"
#include "core/text.hpp"

namespace ps {

const std::array<std::string_view, kTakeColumnCount> kTakeColumns = {
    "time_s",          "torso_qw",        "torso_qx",         "torso_qy",
    "torso_qz",        "l_shoulder_abd",  "l_shoulder_flex",  "l_shoulder_twist",
    "l_elbow_flex",    "r_shoulder_abd",  "r_shoulder_flex",  "r_shoulder_twist",
    "r_elbow_flex",    "l_hip_flex",      "l_hip_abd",        "l_knee_flex",
    "r_hip_flex",      "r_hip_abd",       "r_knee_flex"};

namespace {

constexpr int kFirstAngleColumn = 5;

bool is_blank(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

// Comma-separated fields of a line, trimmed; views into the line so that the
// scanner can give their columns. An empty field points at where it would be.
std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    std::string_view raw = line.substr(start, comma == std::string_view::npos ? line.npos : comma - start);
    std::string_view field = trim(raw);
    if (field.empty()) field = raw.substr(0, 0);
    fields.push_back(field);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

int find_column(std::string_view name) {
  const auto it = std::find(kTakeColumns.begin(), kTakeColumns.end(), name);
  return it == kTakeColumns.end() ? -1 : static_cast<int>(it - kTakeColumns.begin());
}

// An error at a field, with a column even when the field is empty.
template <typename... Args>
Error field_error(const TextScanner& scanner, std::string_view field,
                  fmt::format_string<Args...> format, Args&&... args) {
  return input_error(scanner.file_name(), scanner.line_number(), scanner.column_of(field), format,
                     std::forward<Args>(args)...);
}

Status check_header(const TextScanner& scanner, const std::vector<std::string_view>& fields) {
  const int count = static_cast<int>(fields.size());
  if (!fields[0].empty() && scanner.parse_double(fields[0])) {
    return scanner.error_here("no header line: the first line is a sample, expected the columns {}, ...",
                              quoted(kTakeColumns[0]));
  }
  std::array<int, kTakeColumnCount> seen{};
  for (int i = 0; i < count; ++i) {
    const int known = find_column(fields[i]);
    if (known >= 0 && seen[known]++ > 0) {
      return field_error(scanner, fields[i], "duplicate column {} in the header", quoted(fields[i]));
    }
  }
  for (int i = 0; i < std::min(count, kTakeColumnCount); ++i) {
    const std::string_view expected = kTakeColumns[i];
    if (fields[i] == expected) continue;
    const int known = find_column(fields[i]);
    const bool expected_present = seen[i] > 0;
    if (known < 0 && !expected_present) {
      return field_error(scanner, fields[i], "unknown column {} where column {} should be {} (misspelled?)",
                         quoted(fields[i]), i + 1, quoted(expected));
    }
    if (known < 0) {
      return field_error(scanner, fields[i], "unknown (extra) column {} in the header",
                         quoted(fields[i]));
    }
    if (!expected_present) {
      return field_error(scanner, fields[i], "missing column {}: column {} should be {}, found {}",
                         quoted(expected), i + 1, quoted(expected), quoted(fields[i]));
    }
    return field_error(scanner, fields[i], "column {} is out of order: column {} should be {}",
                       quoted(fields[i]), i + 1, quoted(expected));
  }
  if (count > kTakeColumnCount) {
    return field_error(scanner, fields[kTakeColumnCount], "extra column {} after {}: a take has exactly {} columns",
                       quoted(fields[kTakeColumnCount]), quoted(kTakeColumns.back()), kTakeColumnCount);
  }
  if (count < kTakeColumnCount) {
    std::string missing;
    for (int i = count; i < kTakeColumnCount; ++i) {
      missing += (missing.empty() ? "" : ", ") + quoted(kTakeColumns[i]);
    }
    return scanner.error_here("missing column{} {} in the header", count + 1 < kTakeColumnCount ? "s" : "",
                              missing);
  }
  return ok();
}

// Normalises (w, x, y, z), refusing a zero (or near-zero) quaternion; scaled first so
// that huge components do not overflow.
bool normalised_quaternion(double w, double x, double y, double z, Quat& out) {
  const double scale = std::max({std::abs(w), std::abs(x), std::abs(y), std::abs(z)});
  if (!(scale > 0.0)) return false;
  Eigen::Vector4d v(w / scale, x / scale, y / scale, z / scale);
  if (scale * v.norm() < 1e-9) return false;
  v.normalize();
  out = Quat(v[0], v[1], v[2], v[3]);
  return true;
}

}  // namespace

Status validate_take(const Take& take) {
  if (take.times_s.size() != take.poses.size()) {
    return make_error(ErrorKind::internal, "take has {} times but {} poses", take.times_s.size(),
                      take.poses.size());
  }
  if (take.samples() < 2) {
    return make_error(ErrorKind::bad_input, "a take needs at least 2 samples, it has {}", take.samples());
  }
  for (int i = 0; i < take.samples(); ++i) {
    const double t = take.times_s[i];
    if (!std::isfinite(t)) return make_error(ErrorKind::bad_input, "sample {}: time is not finite", i);
    if (i > 0 && !(t > take.times_s[i - 1])) {
      return make_error(ErrorKind::bad_input, "sample {}: time {} does not follow {}", i, t,
                        take.times_s[i - 1]);
    }
    if (!(t - take.times_s[0] <= kMaxTakeSeconds)) {
      return make_error(ErrorKind::bad_input, "sample {}: time {} s is more than {} s after the first", i, t,
                        kMaxTakeSeconds);
    }
    const PuppetPose& p = take.poses[i];
    if (!p.torso.coeffs().allFinite() || std::abs(p.torso.norm() - 1.0) > 1e-6) {
      return make_error(ErrorKind::bad_input, "sample {}: torso quaternion is not unit length", i);
    }
    for (int k = 0; k < kPuppetAngleCount; ++k) {
      if (!std::isfinite(puppet_angle(p, k))) {
        return make_error(ErrorKind::bad_input, "sample {}: {} is not finite", i,
                          kTakeColumns[kFirstAngleColumn + k]);
      }
    }
  }
  return ok();
}

Expected<Take> parse_take(std::string_view text, const std::string& file_name) {
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  if (text.empty()) return input_error(file_name, 0, 0, "empty file: expected a take header");
  if (looks_binary(text)) {
    return input_error(file_name, 0, 0, "binary data (control bytes), not a take file");
  }
  TextScanner scanner(text, file_name);
  Take take;
  take.source = file_name;
  // A sample line holds at least 19 numbers and 18 commas: never reserve more.
  take.times_s.reserve(text.size() / (2 * kTakeColumnCount));
  take.poses.reserve(text.size() / (2 * kTakeColumnCount));
  bool have_header = false;
  int last_line = 0;
  std::array<double, kTakeColumnCount> values{};
  while (scanner.next_line()) {
    const std::string_view line = scanner.line();
    if ((!line.empty() && line.front() == '#') || trim(line).empty()) continue;
    last_line = scanner.line_number();
    const auto fields = split_fields(line);
    if (!have_header) {
      if (auto status = check_header(scanner, fields); !status) return status.take_error();
      have_header = true;
      continue;
    }
    if (fields.size() != static_cast<std::size_t>(kTakeColumnCount)) {
      return scanner.error_here("{} fields on a sample line, expected {}", fields.size(), kTakeColumnCount);
    }
    for (int c = 0; c < kTakeColumnCount; ++c) {
      if (fields[c].empty()) {
        return field_error(scanner, fields[c], "empty field for column {}", quoted(kTakeColumns[c]));
      }
      auto value = scanner.parse_double(fields[c]);
      if (!value) {
        Error error = value.take_error();
        error.message += fmt::format(" in column {}", quoted(kTakeColumns[c]));
        return error;
      }
      values[c] = *value;
    }
    if (!take.times_s.empty() && !(values[0] > take.times_s.back())) {
      return field_error(scanner, fields[0], "time {} s does not increase (the previous sample is at {} s)",
                         values[0], take.times_s.back());
    }
    // Times are finite (parse_double) and increasing; an hour-long span is absurd for
    // a puppet take and would make retargeting and playback sized by it run away.
    if (!take.times_s.empty() && !(values[0] - take.times_s.front() <= kMaxTakeSeconds)) {
      return field_error(scanner, fields[0], "time {} s is more than {} s after the first sample ({} s)",
                         values[0], kMaxTakeSeconds, take.times_s.front());
    }
    PuppetPose pose;
    if (!normalised_quaternion(values[1], values[2], values[3], values[4], pose.torso)) {
      return field_error(scanner, fields[1], "zero torso quaternion ({}, {}, {}, {})", values[1], values[2],
                         values[3], values[4]);
    }
    for (int k = 0; k < kPuppetAngleCount; ++k) puppet_angle(pose, k) = values[kFirstAngleColumn + k];
    take.times_s.push_back(values[0]);
    take.poses.push_back(pose);
  }
  if (!have_header) {
    return input_error(file_name, scanner.line_number(), 0, "no header line (only comments or blank lines)");
  }
  if (take.samples() < 2) {
    return input_error(file_name, last_line, 0, "a take needs at least 2 samples, found {}", take.samples());
  }
  return take;
}

Expected<Take> read_take(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return text.take_error();
  return parse_take(*text, path.string());
}

std::string format_take(const Take& take) {
  std::string out;
  for (int c = 0; c < kTakeColumnCount; ++c) {
    out += kTakeColumns[c];
    out += c + 1 < kTakeColumnCount ? ',' : '\n';
  }
  std::size_t gap = 0;
  for (int i = 0; i < take.samples(); ++i) {
    for (; gap < take.gaps.size() && take.gaps[gap].to_s <= take.times_s[i]; ++gap) {
      const TakeGap& g = take.gaps[gap];
      out += fmt::format("# gap: no samples for {:.3f} s, from {:.3f} s to {:.3f} s (device disconnected or "
                         "frames lost)\n",
                         g.to_s - g.from_s, g.from_s, g.to_s);
    }
    const PuppetPose& p = take.poses[i];
    out += fmt::format("{},{},{},{},{}", take.times_s[i], p.torso.w(), p.torso.x(), p.torso.y(),
                       p.torso.z());
    for (int k = 0; k < kPuppetAngleCount; ++k) out += fmt::format(",{}", puppet_angle(p, k));
    out += '\n';
  }
  return out;
}

Status write_take(const Take& take, const std::filesystem::path& path) {
  if (auto status = validate_take(take); !status) {
    Error error = status.take_error();
    error.file = path.string();
    return error;
  }
  return write_file_atomic(path, format_take(take));
}

}  // namespace ps
