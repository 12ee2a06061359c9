// The web API's JSON request bodies, parsed and type-checked without a socket (the
// server's handlers and fuzz/fuzz_json_bodies.cpp share them): every problem is a
// usage error (HTTP 400) naming the field, never an exception.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/query_settings.hpp"
#include "core/error.hpp"
#include "puppet/take_file.hpp"

namespace ps::server {

// A JSON object, or a usage error saying where the text stops being one.
Expected<nlohmann::json> parse_json_body(std::string_view text);

// "take" (the text of a take file) and the optional "name" it is reported under,
// parsed, and no longer than a query may be (app/query.hpp: kMaxQuerySeconds).
Expected<Take> body_take(const nlohmann::json& body);

// "frames": up to kMaxPostedFrames {angles: [14 numbers], torso: [w, x, y, z]}.
constexpr std::size_t kMaxPostedFrames = 1000;
Expected<std::vector<PuppetPose>> body_frames(const nlohmann::json& body);

// "frames": {t (seconds, strictly increasing), angles: [14 numbers], torso: [w, x, y,
// z]}, up to kMaxTimedFrames (a query's longest duration at 60 Hz): a performance made
// on the page (keyframes played back), as a take that validate_take accepts.
constexpr std::size_t kMaxTimedFrames = 7200;
Expected<Take> body_timed_frames(const nlohmann::json& body);

// A /api/live/query body's time range (host seconds): "to_s" (default now_s), and
// "from_s" or "seconds" before it (default 3).
struct TimeRange {
  double from_s = 0;
  double to_s = 0;
};
Expected<TimeRange> body_time_range(const nlohmann::json& body, double now_s);

// JSON text that never throws: bytes that are not UTF-8 (an index may hold a Latin-1
// description, an error message may quote the body) become U+FFFD.
std::string dump_json(const nlohmann::json& value);

}  // namespace ps::server
