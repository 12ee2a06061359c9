#include "server/body.hpp"

#include <cmath>

#include "app/query.hpp"
#include "core/json_text.hpp"

namespace ps::server {

using nlohmann::json;

namespace {

const char* type_name(const json& value) { return value.type_name(); }

Expected<double> number_field(const json& body, const char* field) {
  const auto& value = body.at(field);
  if (!value.is_number()) {
    return make_error(ErrorKind::usage, "\"{}\" must be a number, not {}", field, type_name(value));
  }
  const double number = value.get<double>();
  if (!std::isfinite(number)) return make_error(ErrorKind::usage, "\"{}\" must be finite", field);
  return number;
}

Expected<PuppetPose> pose_from_json(const json& item, std::size_t index) {
  const auto bad = [index](const std::string& what) {
    return make_error(ErrorKind::usage, "frames[{}]: {}", index, what);
  };
  if (!item.is_object()) return bad("a frame must be an object {angles, torso}");
  PuppetPose pose;
  const auto angles = item.find("angles");
  if (angles == item.end() || !angles->is_array() || angles->size() != kPuppetAngleCount) {
    return bad(fmt::format("\"angles\" must be an array of {} numbers", kPuppetAngleCount));
  }
  for (int a = 0; a < kPuppetAngleCount; ++a) {
    const auto& v = (*angles)[static_cast<std::size_t>(a)];
    if (!v.is_number() || !std::isfinite(v.get<double>())) return bad(fmt::format("angles[{}] is not a finite number", a));
    puppet_angle(pose, a) = v.get<double>();
  }
  if (const auto torso = item.find("torso"); torso != item.end()) {
    if (!torso->is_array() || torso->size() != 4) return bad("\"torso\" must be a quaternion [w, x, y, z]");
    double q[4];
    for (std::size_t k = 0; k < 4; ++k) {
      const auto& v = (*torso)[k];
      if (!v.is_number()) return bad(fmt::format("torso[{}] is not a number", k));
      q[k] = v.get<double>();
    }
    pose.torso = Quat(q[0], q[1], q[2], q[3]);
  }
  const double norm = pose.torso.norm();
  if (!std::isfinite(norm) || norm < 1e-9) return bad("the torso quaternion is zero or not finite");
  pose.torso.normalize();
  return pose;
}

}  // namespace

Expected<json> parse_json_body(std::string_view text) {
  // No exceptions: the parser's message quotes the body, which may not be UTF-8.
  json body = json::parse(text.begin(), text.end(), nullptr, false);
  if (body.is_discarded()) {
    return make_error(ErrorKind::usage, "the request body is not JSON (or not UTF-8)");
  }
  if (!body.is_object()) return make_error(ErrorKind::usage, "the request body must be a JSON object");
  return body;
}

Expected<Take> body_take(const json& body) {
  const auto take = body.find("take");
  if (take == body.end() || !take->is_string()) {
    return make_error(ErrorKind::usage, "the body needs \"take\": the text of a take file");
  }
  std::string name = "upload.take.csv";
  if (const auto given = body.find("name"); given != body.end()) {
    if (!given->is_string()) {
      return make_error(ErrorKind::usage, "\"name\" must be a string (the take's file name), not {}",
                        type_name(*given));
    }
    name = given->get<std::string>();
  }
  auto parsed = parse_take(take->get_ref<const std::string&>(), name);
  if (!parsed) return parsed.take_error();
  if (auto fits = check_query_duration(*parsed); !fits) return fits.take_error();
  return parsed;
}

Expected<std::vector<PuppetPose>> body_frames(const json& body) {
  const auto frames = body.find("frames");
  if (frames == body.end() || !frames->is_array() || frames->size() > kMaxPostedFrames) {
    return make_error(ErrorKind::usage, "the body needs \"frames\": up to {} {{angles, torso}} objects",
                      kMaxPostedFrames);
  }
  std::vector<PuppetPose> poses;
  poses.reserve(frames->size());
  for (std::size_t i = 0; i < frames->size(); ++i) {
    auto pose = pose_from_json((*frames)[i], i);
    if (!pose) return pose.take_error();
    poses.push_back(*pose);
  }
  return poses;
}

Expected<Take> body_timed_frames(const json& body) {
  const auto frames = body.find("frames");
  if (frames == body.end() || !frames->is_array() || frames->size() < 2 || frames->size() > kMaxTimedFrames) {
    return make_error(ErrorKind::usage, "the body needs \"frames\": 2 to {} {{t, angles, torso}} objects",
                      kMaxTimedFrames);
  }
  Take take;
  take.source = "performance";
  for (std::size_t i = 0; i < frames->size(); ++i) {
    const json& item = (*frames)[i];
    auto pose = pose_from_json(item, i);
    if (!pose) return pose.take_error();
    const auto t = item.find("t");
    if (t == item.end() || !t->is_number() || !std::isfinite(t->get<double>())) {
      return make_error(ErrorKind::usage, "frames[{}].t must be a number of seconds", i);
    }
    if (!take.times_s.empty() && !(t->get<double>() > take.times_s.back())) {
      return make_error(ErrorKind::usage, "frames[{}].t ({}) is not after the frame before it ({})", i,
                        t->get<double>(), take.times_s.back());
    }
    take.times_s.push_back(t->get<double>());
    take.poses.push_back(*pose);
  }
  if (auto valid = validate_take(take); !valid) return valid.take_error();
  if (auto fits = check_query_duration(take); !fits) return fits.take_error();
  return take;
}

Expected<TimeRange> body_time_range(const json& body, double now_s) {
  TimeRange range{0, now_s};
  if (body.contains("to_s")) {
    auto to = number_field(body, "to_s");
    if (!to) return to.take_error();
    range.to_s = *to;
  }
  if (body.contains("from_s")) {
    auto from = number_field(body, "from_s");
    if (!from) return from.take_error();
    range.from_s = *from;
  } else {
    double seconds = 3.0;
    if (body.contains("seconds")) {
      auto given = number_field(body, "seconds");
      if (!given) return given.take_error();
      seconds = *given;
    }
    range.from_s = range.to_s - seconds;
  }
  return range;
}

std::string dump_json(const json& value) { return json_text(value); }

}  // namespace ps::server
