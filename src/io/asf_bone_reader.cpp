// Reading one ASF bone block ("begin" ... "end") and the field helpers the ASF
// reader shares (see asf_lines.hpp).
#include <algorithm>
#include <limits>

#include "io/asf_lines.hpp"

namespace ps::asf {

namespace {

char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }
bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; }

// A limit: a finite number, or inf / -inf as the Acclaim spec allows.
Expected<double> limit_number(const TextScanner& s, std::string_view token) {
  std::string_view t = token;
  double sign = 1.0;
  if (!t.empty() && (t.front() == '-' || t.front() == '+')) {
    sign = t.front() == '-' ? -1.0 : 1.0;
    t.remove_prefix(1);
  }
  if (iequals(t, "inf")) return sign * std::numeric_limits<double>::infinity();
  return s.parse_double(token);
}

}  // namespace

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

std::optional<AsfDof> dof_from_name(std::string_view token) {
  static constexpr std::pair<std::string_view, AsfDof> kNames[] = {
      {"tx", AsfDof::tx}, {"ty", AsfDof::ty}, {"tz", AsfDof::tz}, {"rx", AsfDof::rx},
      {"ry", AsfDof::ry}, {"rz", AsfDof::rz}, {"l", AsfDof::l}};
  for (const auto& [name, dof] : kNames) {
    if (iequals(token, name)) return dof;
  }
  return std::nullopt;
}

Status Lines::line_done() {
  std::string_view extra;
  if (s.next_token(extra)) {
    return s.error_at(extra, "unexpected {} at the end of the line", ps::quoted(extra));
  }
  return ok();
}

Expected<double> Lines::number(std::string_view what) {
  std::string_view token;
  if (!s.next_token(token)) return s.error_here("'{}' needs more numbers", what);
  return s.parse_double(token);
}

Expected<Vec3> Lines::vec3(std::string_view what) {
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    auto value = number(what);
    if (!value) return value.take_error();
    v[i] = *value;
  }
  return v;
}

Expected<std::array<Axis, 3>> Lines::axis_order(std::string_view token) const {
  std::array<Axis, 3> order{};
  bool used[3] = {false, false, false};
  if (token.size() != 3) {
    return s.error_at(token, "axis order must be three of X, Y, Z, found {}", ps::quoted(token));
  }
  for (int i = 0; i < 3; ++i) {
    const auto axis = axis_from_char(token[i]);
    if (!axis || used[static_cast<int>(*axis)]) {
      return s.error_at(token, "axis order must be a permutation of XYZ, found {}", ps::quoted(token));
    }
    used[static_cast<int>(*axis)] = true;
    order[i] = *axis;
  }
  return order;
}

Status Lines::limit_pairs(std::string_view from,
                          std::vector<std::pair<double, double>>& limits) const {
  std::size_t i = 0;
  const auto skip = [&] { while (i < from.size() && is_blank(from[i])) ++i; };
  const auto read_number = [&]() -> Expected<double> {
    skip();
    const std::size_t start = i;
    while (i < from.size() && !is_blank(from[i]) && from[i] != ')' && from[i] != '(') ++i;
    if (start == i) return s.error_at(from.substr(start, 0), "limits need two numbers per '(...)'");
    return limit_number(s, from.substr(start, i - start));
  };
  for (;;) {
    skip();
    if (i == from.size()) return ok();
    if (from[i] != '(') return s.error_at(from.substr(i, 1), "expected '(' in limits");
    ++i;
    auto lo = read_number();
    if (!lo) return lo.take_error();
    auto hi = read_number();
    if (!hi) return hi.take_error();
    skip();
    if (i == from.size() || from[i] != ')') {
      return s.error_at(from.substr(std::min(i, from.size())), "expected ')' after two limits");
    }
    ++i;
    limits.emplace_back(*lo, *hi);
  }
}

Status read_bone(Lines& in, int begin_line, RawBone& out) {
  TextScanner& s = in.s;
  AsfBone& bone = out.bone;
  bone.line = begin_line;
  double& raw_length = out.length;
  Vec3& raw_axis = out.axis;
  bool have_name = false, have_direction = false, have_length = false, 
       have_axis = false, have_dof = false, in_limits = false, ended = false;
  int limits_line = 0;
  std::string_view& name_token = out.name;
  bool& have_id = out.has_id;
  while (in.next_content_line()) {
    const std::string_view key = in.first;
    if (key.front() == ':') return in.unterminated("bone block", begin_line);
    if (in_limits && key.front() == '(') {
      const std::string_view line = s.line();
      const std::size_t from = static_cast<std::size_t>(key.data() - line.data());
      if (Status st = in.limit_pairs(line.substr(from), bone.limits); !st) return st;
      s.rest_of_line();
      continue;
    }
    in_limits = false;
    auto once = [&](bool& flag) -> Status {
      if (flag) return s.error_at(key, "bone field {} given twice", ps::quoted(key));
      flag = true;
      return ok();
    };
    Status st = ok();
    if (key == "end") {
      ended = true;
      break;
    } else if (key == "id") {
      if (!(st = once(have_id))) return st;
      std::string_view token;
      if (!s.next_token(token)) return s.error_at(key, "id needs a number");
      auto id = s.parse_integer(token);
      if (!id) return id.take_error();
      if (*id < std::numeric_limits<int>::min() || *id > std::numeric_limits<int>::max()) {
        return s.error_at(token, "bone id {} out of range", ps::quoted(token));
      }
      bone.id = static_cast<int>(*id);
    } else if (key == "name") {
      if (!(st = once(have_name))) return st;
      if (!s.next_token(name_token)) return s.error_at(key, "bone name is missing");
      if (name_token == "root") return s.error_at(name_token, "a bone may not be called 'root'");
      if (const std::size_t bad = invalid_utf8_at(name_token); bad != std::string_view::npos) {
        return input_error(s.file_name(), s.line_number(), s.column_of(name_token) + static_cast<int>(bad),
                           "bone name {} is not UTF-8 (byte 0x{:02X}); save the file as UTF-8",
                           ps::quoted(name_token), static_cast<unsigned char>(name_token[bad]));
      }
      bone.name = std::string(name_token);
    } else if (key == "direction") {
      if (!(st = once(have_direction))) return st;
      auto v = in.vec3(key);
      if (!v) return v.take_error();
      bone.direction = *v;
    } else if (key == "length") {
      if (!(st = once(have_length))) return st;
      auto v = in.number(key);
      if (!v) return v.take_error();
      if (*v < 0.0) return s.error_here("bone length {} is negative", *v);
      raw_length = *v;
    } else if (key == "axis") {
      if (!(st = once(have_axis))) return st;
      auto v = in.vec3(key);
      if (!v) return v.take_error();
      raw_axis = *v;
      std::string_view token;
      if (s.next_token(token)) {
        auto order = in.axis_order(token);
        if (!order) return order.take_error();
        bone.axis_order = *order;
      }
    } else if (key == "dof") {
      if (!(st = once(have_dof))) return st;
      std::string_view token;
      bool seen[7] = {};
      while (s.next_token(token)) {
        const auto dof = dof_from_name(token);
        if (!dof) {
          return s.error_at(token, "unknown dof {} (expected rx ry rz tx ty tz)", ps::quoted(token));
        }
        if (*dof == AsfDof::l) {
          return located_error(ErrorKind::unsupported, in.file, s.line_number(), s.column_of(token), "the 'l' (bone length) dof is not supported");
        }
        if (seen[static_cast<int>(*dof)]) return s.error_at(token, "dof {} given twice", ps::quoted(token));
        seen[static_cast<int>(*dof)] = true;
        bone.dofs.push_back(*dof);
      }
    } else if (key == "limits") {
      if (limits_line != 0) return s.error_at(key, "bone field 'limits' given twice");
      limits_line = s.line_number();
      const std::string_view line = s.line();
      const std::size_t from = static_cast<std::size_t>(key.data() - line.data()) + key.size();
      if (Status lp = in.limit_pairs(line.substr(from), bone.limits); !lp) return lp;
      s.rest_of_line();
      in_limits = true;
    } else if (key == "bodymass" || key == "cofmass") {
      auto v = in.number(key);  // Acclaim extras, unused here
      if (!v) return v.take_error();
    } else {
      return s.error_at(key, "unknown bone field {}", ps::quoted(key));
    }
    if (!(st = in.line_done())) return st;
  }
  if (!ended) return in.unterminated("bone block", begin_line);
  if (Status st = in.line_done(); !st) return st;
  const auto missing = [&](const char* field) {
    return input_error(in.file, begin_line, 0, "bone {}has no '{}'",
                       have_name ? ps::quoted(bone.name) + " " : std::string(), field);
  };
  if (!have_name) return missing("name");
  if (!have_direction) return missing("direction");
  if (!have_length) return missing("length");
  if (limits_line != 0 && bone.limits.size() != bone.dofs.size()) {
    return input_error(in.file, limits_line, 0, "bone {} has {} limits for {} dofs",
                       ps::quoted(bone.name), bone.limits.size(), bone.dofs.size());
  }
  const double norm = bone.direction.norm();
  if (norm > 0.0) {
    bone.direction /= norm;
  } else if (raw_length > 0.0) {
    return input_error(in.file, begin_line, 0,
                       "bone {} has a zero direction but length {}", ps::quoted(bone.name), raw_length);
  }
  return ok();
}

}  // namespace ps::asf
