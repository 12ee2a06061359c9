// BVH reader: parses the HIERARCHY iteratively (an explicit stack, depth capped at
// kMaxSkeletonDepth, so hostile nesting gives an error rather than a stack overflow),
// then the MOTION lines straight into a ps::Clip. Decisions (see also bvh.hpp):
// - A joint may have any subset of the six channels, each at most once, position
//   channels before rotation channels; its rotation is the product of its rotation
//   channels in the listed order. A missing CHANNELS line means no channels.
// - An End Site becomes an end-site joint "<parent>_end"; one whose OFFSET is exactly
//   0 0 0 is dropped (the writer adds such End Sites after plain leaf joints).
// - "Frames: 0" is rejected ("no frames"); blank motion lines are skipped.
#include <algorithm>
#include <climits>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "core/file.hpp"
#include "core/text.hpp"
#include "io/bvh.hpp"
#include "io/bvh_internal.hpp"

namespace ps {

namespace {

using namespace bvh_detail;

bool is_blank_char(char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; }

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return (x | 0x20) == (y | 0x20);
         });
}

// "Xposition" / "zrotation" etc.
std::optional<ChannelSpec> parse_channel_name(std::string_view token) {
  if (token.size() != 9) return std::nullopt;
  const auto axis = axis_from_char(token[0]);
  if (!axis) return std::nullopt;
  if (iequals(token.substr(1), "position")) return ChannelSpec{true, *axis};
  if (iequals(token.substr(1), "rotation")) return ChannelSpec{false, *axis};
  return std::nullopt;
}

// Line and column of the first byte looks_binary objects to.
std::pair<int, int> locate_control_byte(std::string_view text) {
  int line = 1;
  int column = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto byte = static_cast<unsigned char>(text[i]);
    if (text[i] == '\n' || (text[i] == '\r' && (i + 1 >= text.size() || text[i + 1] != '\n'))) {
      ++line;
      column = 1;
      continue;
    }
    if (byte < 0x20 && text[i] != '\t' && text[i] != '\r' && text[i] != '\f' && text[i] != '\v') {
      return {line, column};
    }
    ++column;
  }
  return {line, 0};
}

class BvhParser {
 public:
  BvhParser(std::string_view text, const std::string& file_name, const ReadOptions& options)
      : text_(text), scan_(text, file_name), options_(options) {}

  Expected<Clip> run();

 private:
  Status parse_hierarchy();
  Status open_joint(std::string_view keyword, bool root);
  Status parse_offset(std::string_view keyword);
  Status parse_channels(std::string_view keyword);
  Status parse_motion_header();

  ParsedJoint* top() { return stack_.empty() ? nullptr : &header_.joints[stack_.back()]; }
  Error truncated(std::string_view what) const {
    const ParsedJoint* open = stack_.empty() ? nullptr : &header_.joints[stack_.back()];
    if (open != nullptr) {
      return scan_.error_here("truncated file: end of file {} (joint {} opened at line {})", what,
                              ps::quoted(open->name), open->line);
    }
    return scan_.error_here("truncated file: end of file {}", what);
  }

  std::string_view text_;
  TextScanner scan_;
  const ReadOptions& options_;
  BvhHeader header_;
  std::vector<int> stack_;  // joints whose '{' is open
  int pending_ = -1;        // a joint still waiting for its '{'
};

Status BvhParser::parse_hierarchy() {
  std::string_view token;
  if (!scan_.next_token_any(token)) {
    return input_error(scan_.file_name(), std::max(1, scan_.line_number()), 0,
                       "empty file: expected HIERARCHY");
  }
  if (token != "HIERARCHY") {
    return scan_.error_at(token, "expected HIERARCHY, found {}", ps::quoted(token));
  }
  for (;;) {
    if (!scan_.next_token_any(token)) return truncated("inside the HIERARCHY section");
    if (pending_ >= 0) {
      const ParsedJoint& joint = header_.joints[pending_];
      if (token != "{") {
        return scan_.error_at(token, "missing '{{' after {} (line {}), found {}",
                              joint.end_site ? "End Site" : ps::quoted(joint.name), joint.line,
                              ps::quoted(token));
      }
      stack_.push_back(pending_);
      pending_ = -1;
      continue;
    }
    if (token == "ROOT" || token == "JOINT") {
      if (auto s = open_joint(token, token == "ROOT"); !s) return s;
    } else if (token == "End") {
      std::string_view site;
      if (!scan_.next_token(site) || site != "Site") {
        return scan_.error_at(token, "expected 'End Site'");
      }
      if (auto s = open_joint(token, false); !s) return s;
    } else if (token == "OFFSET") {
      if (auto s = parse_offset(token); !s) return s;
    } else if (token == "CHANNELS") {
      if (auto s = parse_channels(token); !s) return s;
    } else if (token == "}") {
      if (stack_.empty()) return scan_.error_at(token, "unmatched '}}'");
      const ParsedJoint& joint = header_.joints[stack_.back()];
      if (!joint.has_offset) {
        return scan_.error_at(token, "{} (line {}) has no OFFSET",
                              joint.end_site ? "End Site" : ps::quoted(joint.name), joint.line);
      }
      stack_.pop_back();
      if (stack_.empty()) return ok();  // the ROOT is closed
    } else if (token == "MOTION") {
      const ParsedJoint* open = top();
      if (open == nullptr) return scan_.error_at(token, "MOTION before any ROOT");
      return scan_.error_at(token,
                            "MOTION inside the hierarchy: missing '}}' for joint {} (line {})",
                            ps::quoted(open->name), open->line);
    } else {
      return scan_.error_at(token, "unknown keyword {} in the HIERARCHY section",
                            ps::quoted(token));
    }
  }
}

Status BvhParser::open_joint(std::string_view keyword, bool root) {
  const bool end_site = keyword == "End";
  ParsedJoint joint;
  joint.line = scan_.line_number();
  joint.end_site = end_site;
  if (root) {
    if (!header_.joints.empty()) {
      return scan_.error_at(keyword, "a second ROOT (the first is at line {})",
                            header_.joints[0].line);
    }
  } else {
    ParsedJoint* parent = top();
    if (parent == nullptr) return scan_.error_at(keyword, "{} outside the ROOT's braces", keyword);
    if (parent->end_site) return scan_.error_at(keyword, "an End Site cannot have children");
    parent->has_children = true;
    joint.parent = stack_.back();
    joint.depth = parent->depth + 1;
    if (joint.depth > kMaxSkeletonDepth) {
      return scan_.error_at(keyword, "joints nested deeper than {} levels", kMaxSkeletonDepth);
    }
  }
  bool opened = false;
  if (!end_site) {
    // The rest of the line is the name (names may hold spaces); a trailing
    // standalone '{' opens the block on the same line.
    std::string_view name = scan_.rest_of_line();
    if (name == "{" ||
        (name.size() >= 2 && name.back() == '{' && is_blank_char(name[name.size() - 2]))) {
      name.remove_suffix(1);
      while (!name.empty() && is_blank_char(name.back())) name.remove_suffix(1);
      opened = true;
    }
    if (name.empty()) return scan_.error_at(keyword, "{} without a name", keyword);
    // Names go into JSON (info --json, the index): they must be UTF-8.
    if (const std::size_t bad = invalid_utf8_at(name); bad != std::string_view::npos) {
      return input_error(scan_.file_name(), scan_.line_number(),
                         scan_.column_of(name) + static_cast<int>(bad),
                         "joint name {} is not UTF-8 (byte 0x{:02X}); save the file as UTF-8",
                         ps::quoted(name), static_cast<unsigned char>(name[bad]));
    }
    const auto [it, inserted] = header_.name_lines.emplace(std::string(name), joint.line);
    if (!inserted) {
      return scan_.error_at(name, "duplicate joint name {} (first at line {})", ps::quoted(name),
                            it->second);
    }
    joint.name = std::string(name);
  }
  header_.joints.push_back(std::move(joint));
  const int index = static_cast<int>(header_.joints.size()) - 1;
  if (opened) {
    stack_.push_back(index);
  } else {
    pending_ = index;
  }
  return ok();
}

Status BvhParser::parse_offset(std::string_view keyword) {
  ParsedJoint* joint = top();
  if (joint == nullptr) return scan_.error_at(keyword, "OFFSET outside a joint");
  if (joint->has_offset) return scan_.error_at(keyword, "a second OFFSET for the same joint");
  if (joint->has_children) return scan_.error_at(keyword, "OFFSET after a child joint");
  for (int i = 0; i < 3; ++i) {
    std::string_view number;
    if (!scan_.next_token(number)) {
      return scan_.error_at(keyword, "OFFSET needs 3 numbers, found {}", i);
    }
    auto value = scan_.parse_double(number);
    if (!value) return value.take_error();
    joint->offset[i] = *value;
  }
  joint->has_offset = true;
  return ok();
}

Status BvhParser::parse_channels(std::string_view keyword) {
  ParsedJoint* joint = top();
  if (joint == nullptr) return scan_.error_at(keyword, "CHANNELS outside a joint");
  if (joint->end_site) return scan_.error_at(keyword, "an End Site cannot have CHANNELS");
  if (joint->has_channels) return scan_.error_at(keyword, "a second CHANNELS for the same joint");
  if (joint->has_children) {
    return scan_.error_at(keyword, "CHANNELS after a child joint (they must come first)");
  }
  std::string_view count_token;
  if (!scan_.next_token(count_token)) return scan_.error_at(keyword, "CHANNELS without a count");
  auto count = scan_.parse_integer(count_token);
  if (!count) return count.take_error();
  if (*count < 0 || *count > 6) {
    return scan_.error_at(count_token, "channel count {} is not between 0 and 6", *count);
  }
  std::vector<std::string_view> names;
  for (std::string_view name; scan_.next_token(name);) names.push_back(name);
  if (static_cast<long long>(names.size()) != *count) {
    return scan_.error_at(count_token, "CHANNELS {} is followed by {} channel names", *count,
                          names.size());
  }
  bool seen[2][3] = {};
  bool had_rotation = false;
  for (const std::string_view name : names) {
    const auto channel = parse_channel_name(name);
    if (!channel) return scan_.error_at(name, "unknown channel {}", ps::quoted(name));
    bool& slot = seen[channel->position ? 0 : 1][static_cast<int>(channel->axis)];
    if (slot) return scan_.error_at(name, "duplicate channel {}", ps::quoted(name));
    slot = true;
    if (channel->position && had_rotation) {
      return scan_.error_at(name, "position channel {} after a rotation channel", ps::quoted(name));
    }
    had_rotation = had_rotation || !channel->position;
    joint->channels.push_back(*channel);
  }
  joint->has_channels = true;
  return ok();
}

Status BvhParser::parse_motion_header() {
  std::string_view token;
  if (!scan_.next_token_any(token)) return truncated("after the hierarchy: no MOTION section");
  if (token == "ROOT") {
    return scan_.error_at(token, "a second ROOT (the first is at line {})", header_.joints[0].line);
  }
  if (token != "MOTION")
    return scan_.error_at(token, "expected MOTION, found {}", ps::quoted(token));
  if (!scan_.next_token_any(token)) return truncated("before 'Frames:'");
  if (token != "Frames:")
    return scan_.error_at(token, "expected 'Frames:', found {}", ps::quoted(token));
  if (!scan_.next_token(token)) return scan_.error_at(token, "'Frames:' without a number");
  auto frames = scan_.parse_integer(token);
  if (!frames) return frames.take_error();
  header_.frames = *frames;
  header_.frames_line = scan_.line_number();
  header_.frames_column = scan_.column_of(token);
  if (header_.frames < 0)
    return scan_.error_at(token, "negative frame count in 'Frames: {}'", header_.frames);
  if (header_.frames == 0) return scan_.error_at(token, "no frames ('Frames: 0')");
  if (header_.frames > INT_MAX)
    return scan_.error_at(token, "'Frames: {}' is too many frames", header_.frames);
  if (!scan_.next_token_any(token)) return truncated("before 'Frame Time:'");
  std::string_view time_word;
  if (token != "Frame" || !scan_.next_token(time_word) || time_word != "Time:") {
    return scan_.error_at(token, "expected 'Frame Time:', found {}", ps::quoted(token));
  }
  if (!scan_.next_token(token)) return scan_.error_at(time_word, "'Frame Time:' without a number");
  auto time = scan_.parse_double(token);
  if (!time) return time.take_error();
  if (!(*time > 0.0)) {
    return scan_.error_at(token, "frame time {} is not a positive number of seconds",
                          ps::quoted(token));
  }
  if (!frame_rate_in_range(1.0 / *time)) {
    return scan_.error_at(token, "frame time {} s is outside {} to {} s ({} to {} fps)",
                          ps::quoted(token), kMinFrameTimeS, kMaxFrameTimeS,
                          1.0 / kMinFrameTimeS, 1.0 / kMaxFrameTimeS);
  }
  header_.frame_time = *time;
  if (std::string_view extra = scan_.rest_of_line(); !extra.empty()) {
    return scan_.error_at(extra, "unexpected {} after the frame time", ps::quoted(extra));
  }
  return ok();
}

Expected<Clip> BvhParser::run() {
  if (auto s = parse_hierarchy(); !s) return s.take_error();
  if (auto s = parse_motion_header(); !s) return s.take_error();
  return read_bvh_motion(header_, scan_, text_, options_);
}

}  // namespace

bool frame_rate_in_range(double fps) {
  constexpr double kSlack = 1e-9;  // "Frame Time: 0.0001" may print as 9.9999999e-05
  return fps >= (1.0 - kSlack) / kMaxFrameTimeS && fps <= (1.0 + kSlack) / kMinFrameTimeS;
}

double guess_bvh_unit_m(double rest_height_units) {
  if (!std::isfinite(rest_height_units) || !(std::abs(rest_height_units) > 1e-9)) return 0.01;
  const double height = std::abs(rest_height_units);
  double best = 0.01;
  double best_distance = INFINITY;
  for (const double unit : {1.0, 0.01, 0.001, 0.0254}) {
    const double distance = std::abs(std::log(height * unit / 1.7));
    if (distance < best_distance) {
      best = unit;
      best_distance = distance;
    }
  }
  return best;
}

Expected<Clip> parse_bvh(std::string_view text, const std::string& file_name,
                         const ReadOptions& options) {
  if (options.bvh_unit_m && !(*options.bvh_unit_m > 0.0 && std::isfinite(*options.bvh_unit_m))) {
    return make_error(ErrorKind::usage, "BVH unit {} m is not a positive number",
                      *options.bvh_unit_m);
  }
  if (looks_binary(text)) {
    const auto [line, column] = locate_control_byte(text);
    return input_error(file_name, line, column, "binary data in a BVH file (a control byte)");
  }
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte-order mark
  return BvhParser(text, file_name, options).run();
}

Expected<Clip> read_bvh(const std::filesystem::path& path, const ReadOptions& options) {
  auto text = read_file(path);
  if (!text) return text.take_error();
  return parse_bvh(*text, path.string(), options);
}

}  // namespace ps
