// Acclaim ASF skeleton reader: sections :version, :name, :units, :documentation,
// :root, :bonedata and :hierarchy, line by line through TextScanner.
//
// Choices the format leaves open (see also asf_amc.hpp):
// - Directions are normalised. A zero direction is accepted only with length 0
//   (a zero-length bone); with a positive length it is an error.
// - Limits may be written "(-inf inf)" as the Acclaim spec allows; NaN is rejected.
// - The 'l' (bone stretch) dof is rejected as unsupported.
// - Every bone must appear in :hierarchy exactly once as a child; cycles and unknown
//   names are errors. Deep chains are fine here (no recursion); build_clip rejects
//   skeletons deeper than kMaxSkeletonDepth.
// - :units may come anywhere: lengths and angles are converted once at the end.
#include <cmath>
#include <limits>
#include <optional>
#include <unordered_map>

#include "core/file.hpp"
#include "core/text.hpp"
#include "io/asf_amc.hpp"
#include "io/asf_lines.hpp"

namespace ps {

int AsfSkeleton::find_bone(std::string_view bone_name) const {
  for (std::size_t i = 0; i < bones.size(); ++i) {
    if (bones[i].name == bone_name) return static_cast<int>(i);
  }
  return -1;
}

namespace {

using asf::iequals;
using asf::dof_from_name;

constexpr int kUnassigned = -2;  // parent of a bone not (yet) in :hierarchy

class AsfParser {
 public:
  AsfParser(std::string_view text, const std::string& file) : text_(text), in_(text, file) {
    out_.file = file;
  }
  Expected<AsfSkeleton> run();

 private:
  // Section readers consume lines up to the next ':' keyword line, which they leave
  // current with its keyword in first_; they return whether such a line is pending.
  Expected<bool> skip_section();
  Expected<bool> units();
  Expected<bool> root();
  Expected<bool> bonedata();
  Expected<bool> hierarchy();
  Status add_bone(int begin_line);
  Status finish();

  bool next_content_line() { return in_.next_content_line(); }
  Status line_done() { return in_.line_done(); }
  Expected<Vec3> vec3(std::string_view what) { return in_.vec3(what); }
  Error unterminated(std::string_view what, int begin_line) const {
    return in_.unterminated(what, begin_line);
  }

  std::string_view text_;
  asf::Lines in_;
  TextScanner& s_ = in_.s;
  std::string_view& first_ = in_.first;
  AsfSkeleton out_;
  std::unordered_map<std::string_view, int> by_name_;  // views into the text
  std::vector<double> raw_lengths_;                    // ASF length units
  std::vector<Vec3> raw_axes_;                         // ASF angle units
  std::vector<int> hierarchy_line_;                    // where each bone got its parent
  double length_value_ = 1.0;  // :units length; metres per unit = 0.0254 / length
  bool degrees_ = true;
  bool have_units_ = false, have_root_ = false, have_bones_ = false, have_hierarchy_ = false;
  Vec3 root_position_raw_ = Vec3::Zero();
  Vec3 root_orientation_raw_ = Vec3::Zero();
  int root_position_line_ = 0, root_orientation_line_ = 0;
};

Expected<AsfSkeleton> AsfParser::run() {
  if (text_.empty()) return input_error(out_.file, 1, 0, "empty ASF file");
  if (looks_binary(text_)) {
    while (s_.next_line()) {
      if (looks_binary(s_.line())) return s_.error_here("binary data in an ASF file");
    }
  }
  bool pending = next_content_line();
  if (!pending) return s_.error_here("ASF file has no content");
  while (pending) {
    const std::string_view key = first_;
    if (key.front() != ':') {
      return s_.error_at(key, "expected a section keyword such as :bonedata, found {}", ps::quoted(key));
    }
    Expected<bool> next = false;
    if (key == ":version" || key == ":name") {
      if (key == ":name") out_.name = valid_utf8(s_.rest_of_line());
      next = skip_section();
    } else if (key == ":documentation") {
      next = skip_section();
    } else if (key == ":units") {
      if (have_units_) return s_.error_at(key, "second :units section");
      have_units_ = true;
      next = units();
    } else if (key == ":root") {
      if (have_root_) return s_.error_at(key, "second :root section");
      have_root_ = true;
      next = root();
    } else if (key == ":bonedata") {
      if (have_bones_) return s_.error_at(key, "second :bonedata section");
      have_bones_ = true;
      next = bonedata();
    } else if (key == ":hierarchy") {
      if (have_hierarchy_) return s_.error_at(key, "second :hierarchy section");
      if (!have_bones_) return s_.error_at(key, ":hierarchy comes before :bonedata");
      have_hierarchy_ = true;
      next = hierarchy();
    } else {
      return s_.error_at(key, "unknown section {}", ps::quoted(key));
    }
    if (!next) return next.take_error();
    pending = *next;
  }
  if (Status done = finish(); !done) return done.take_error();
  return std::move(out_);
}

Expected<bool> AsfParser::skip_section() {
  while (next_content_line()) {
    if (first_.front() == ':') return true;
  }
  return false;
}

// "mass 1.0 length 0.45 angle deg", on the :units line and/or the lines after it.
Expected<bool> AsfParser::units() {
  auto pairs_on_line = [&](std::string_view key) -> Status {
    for (;;) {
      std::string_view value;
      if (!s_.next_token(value)) return s_.error_at(key, "unit {} has no value", ps::quoted(key));
      if (iequals(key, "angle")) {
        if (iequals(value, "deg") || iequals(value, "degrees")) {
          degrees_ = true;
        } else if (iequals(value, "rad") || iequals(value, "radians")) {
          degrees_ = false;
        } else {
          return s_.error_at(value, "angle unit must be deg or rad, found {}", ps::quoted(value));
        }
      } else if (iequals(key, "length") || iequals(key, "mass")) {
        auto v = s_.parse_double(value);
        if (!v) return v.take_error();
        if (iequals(key, "length")) {
          if (!(*v > 0.0)) return s_.error_at(value, "length unit must be positive");
          length_value_ = *v;
        }
      } else {
        return s_.error_at(key, "unknown unit {}", ps::quoted(key));
      }
      if (!s_.next_token(key)) return ok();
    }
  };
  std::string_view key;
  if (s_.next_token(key)) {
    if (Status st = pairs_on_line(key); !st) return st.take_error();
  }
  while (next_content_line()) {
    if (first_.front() == ':') return true;
    if (Status st = pairs_on_line(first_); !st) return st.take_error();
  }
  return false;
}

Expected<bool> AsfParser::root() {
  if (Status st = line_done(); !st) return st.take_error();
  while (next_content_line()) {
    const std::string_view key = first_;
    if (key.front() == ':') return true;
    if (key == "order") {
      std::string_view token;
      bool seen[7] = {};
      while (s_.next_token(token)) {
        const auto dof = dof_from_name(token);
        if (!dof || *dof == AsfDof::l) {
          return s_.error_at(token, "unknown root channel {} (expected TX TY TZ RX RY RZ)", ps::quoted(token));
        }
        if (seen[static_cast<int>(*dof)]) return s_.error_at(token, "root channel {} given twice", ps::quoted(token));
        seen[static_cast<int>(*dof)] = true;
        out_.root_order.push_back(*dof);
      }
    } else if (key == "axis") {
      std::string_view token;
      if (!s_.next_token(token)) return s_.error_at(key, "root axis needs an order such as XYZ");
      auto order = in_.axis_order(token);
      if (!order) return order.take_error();
      out_.root_axis_order = *order;
    } else if (key == "position" || key == "orientation") {
      auto v = vec3(key);
      if (!v) return v.take_error();
      (key == "position" ? root_position_raw_ : root_orientation_raw_) = *v;
      (key == "position" ? root_position_line_ : root_orientation_line_) = s_.line_number();
    } else {
      return s_.error_at(key, "unknown :root field {}", ps::quoted(key));
    }
    if (Status st = line_done(); !st) return st.take_error();
  }
  return false;
}

Expected<bool> AsfParser::bonedata() {
  if (Status st = line_done(); !st) return st.take_error();
  while (next_content_line()) {
    if (first_.front() == ':') return true;
    if (first_ != "begin") return s_.error_at(first_, "expected 'begin' of a bone, found {}", ps::quoted(first_));
    if (Status st = line_done(); !st) return st.take_error();
    if (Status st = add_bone(s_.line_number()); !st) return st.take_error();
  }
  return false;
}

Status AsfParser::add_bone(int begin_line) {
  asf::RawBone raw;
  if (Status st = asf::read_bone(in_, begin_line, raw); !st) return st;
  const int index = static_cast<int>(out_.bones.size());
  if (const auto [it, added] = by_name_.emplace(raw.name, index); !added) {
    return input_error(out_.file, begin_line, 0, "duplicate bone name {} (first at line {})",
                       ps::quoted(raw.name), out_.bones[it->second].line);
  }
  raw.bone.parent = kUnassigned;
  if (!raw.has_id) raw.bone.id = index + 1;
  out_.bones.push_back(std::move(raw.bone));
  raw_lengths_.push_back(raw.length);
  raw_axes_.push_back(raw.axis);
  hierarchy_line_.push_back(0);
  return ok();
}

// "begin", then lines "parent child child ...", then "end".
Expected<bool> AsfParser::hierarchy() {
  if (Status st = line_done(); !st) return st.take_error();
  if (!next_content_line()) return s_.error_here(":hierarchy is empty (truncated file?)");
  if (first_ != "begin") return s_.error_at(first_, "expected 'begin' after :hierarchy, found {}", ps::quoted(first_));
  const int begin_line = s_.line_number();
  if (Status st = line_done(); !st) return st.take_error();
  bool ended = false;
  while (next_content_line()) {
    if (first_.front() == ':') return unterminated(":hierarchy", begin_line);
    if (first_ == "end") {
      if (Status st = line_done(); !st) return st.take_error();
      ended = true;
      break;
    }
    int parent = -1;
    if (first_ != "root") {
      const auto it = by_name_.find(first_);
      if (it == by_name_.end()) return s_.error_at(first_, "unknown bone {} in :hierarchy", ps::quoted(first_));
      parent = it->second;
    }
    std::string_view child;
    while (s_.next_token(child)) {
      if (child == "root") return s_.error_at(child, "the root cannot be a child");
      const auto it = by_name_.find(child);
      if (it == by_name_.end()) return s_.error_at(child, "unknown bone {} in :hierarchy", ps::quoted(child));
      AsfBone& bone = out_.bones[it->second];
      if (bone.parent != kUnassigned) {
        return s_.error_at(child, "bone {} already has a parent (line {})", ps::quoted(child),
                           hierarchy_line_[it->second]);
      }
      if (it->second == parent) return s_.error_at(child, "bone {} is its own parent", ps::quoted(child));
      bone.parent = parent;
      hierarchy_line_[it->second] = s_.line_number();
    }
  }
  if (!ended) return unterminated(":hierarchy", begin_line);
  while (next_content_line()) {
    if (first_.front() == ':') return true;
    return s_.error_at(first_, "unexpected {} after the end of :hierarchy", ps::quoted(first_));
  }
  return false;
}

Status AsfParser::finish() {
  const int last = s_.line_number();
  if (!have_root_) return input_error(out_.file, last, 0, "ASF file has no :root section");
  if (!have_bones_) return input_error(out_.file, last, 0, "ASF file has no :bonedata section");
  if (!have_hierarchy_) return input_error(out_.file, last, 0, "ASF file has no :hierarchy section");
  const int count = static_cast<int>(out_.bones.size());
  for (const AsfBone& bone : out_.bones) {
    if (bone.parent == kUnassigned) {
      return input_error(out_.file, bone.line, 0, "bone {} is not in :hierarchy", ps::quoted(bone.name));
    }
  }
  // Cycle check without recursion: 0 = unvisited, 1 = on the current walk, 2 = reaches the root.
  std::vector<unsigned char> state(count, 0);
  std::vector<int> walk;
  for (int start = 0; start < count; ++start) {
    walk.clear();
    int b = start;
    while (b >= 0 && state[b] == 0) {
      state[b] = 1;
      walk.push_back(b);
      b = out_.bones[b].parent;
    }
    if (b >= 0 && state[b] == 1) {
      return input_error(out_.file, hierarchy_line_[b], 0,
                         "cycle in :hierarchy through bone {}", ps::quoted(out_.bones[b].name));
    }
    for (const int w : walk) state[w] = 2;
  }
  const double unit_m = 0.0254 / length_value_;
  const double to_deg = degrees_ ? 1.0 : rad_to_deg(1.0);
  out_.length_unit_m = unit_m;
  out_.angles_in_degrees = degrees_;
  out_.root_position_m = root_position_raw_ * unit_m;
  out_.root_orientation_deg = root_orientation_raw_ * to_deg;
  // Finite as written, but past a double once scaled to metres or degrees.
  if (!out_.root_position_m.allFinite()) {
    return input_error(out_.file, root_position_line_, 0, "the root's position is too far out");
  }
  if (!out_.root_orientation_deg.allFinite()) {
    return input_error(out_.file, root_orientation_line_, 0, "the root's orientation angles are too large");
  }
  for (int i = 0; i < count; ++i) {
    out_.bones[i].length_m = raw_lengths_[i] * unit_m;
    out_.bones[i].axis_deg = raw_axes_[i] * to_deg;
    if (!std::isfinite(out_.bones[i].length_m)) {
      return input_error(out_.file, out_.bones[i].line, 0, "bone {} is too long", ps::quoted(out_.bones[i].name));
    }
    if (!out_.bones[i].axis_deg.allFinite()) {
      return input_error(out_.file, out_.bones[i].line, 0, "bone {}'s axis angles are too large",
                         ps::quoted(out_.bones[i].name));
    }
  }
  return ok();
}

}  // namespace

Expected<AsfSkeleton> parse_asf(std::string_view text, const std::string& file_name) {
  return AsfParser(text, file_name).run();
}

Expected<AsfSkeleton> read_asf(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return text.take_error();
  return parse_asf(*text, path.string());
}

}  // namespace ps
