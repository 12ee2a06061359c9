// The JSON API of docs/api.md: behaviours, previews, BVH export, queries from an
// uploaded take or from the live frames, and the live stream.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>

#include <fmt/format.h>

#include "app/export.hpp"
#include "app/preview.hpp"
#include "app/query_json.hpp"
#include "app/query_settings.hpp"
#include "server/body.hpp"
#include "server/results.hpp"
#include "io/bvh.hpp"
#include "io/motion_writer.hpp"
#include "io/motion_file.hpp"
#include "retrieval/settings.hpp"
#include "retrieval/weights.hpp"
#include "server/state.hpp"

namespace ps::server {

namespace {

using nlohmann::json;

// The feature joints' bones: head, arms and legs, and the torso as neck to each hip.
constexpr int kBones[][2] = {{0, 13}, {0, 1}, {0, 2}, {1, 3}, {3, 5}, {2, 4},  {4, 6},
                             {7, 9},  {9, 11}, {8, 10}, {10, 12}, {7, 8}, {0, 7}, {0, 8}};

float rounded(float v) { return std::round(v * 1e4f) / 1e4f; }

// Previews kept as JSON text (about 25 kB per second of motion).
constexpr std::size_t kPreviewCacheSize = 256;

json joint_names() {
  json names = json::array();
  for (int j = 0; j < kFeatureJointCount; ++j) names.push_back(std::string(feature_joint_name(j)));
  return names;
}

json bones() {
  json out = json::array();
  for (const auto& bone : kBones) out.push_back({bone[0], bone[1]});
  return out;
}

// Retargeted onto each skeleton group's skeleton (s.poser's is only for drawing);
// settings validated against the index as every query's are (app/query_settings.hpp),
// the behaviours narrowed by `filter` (results.hpp). Empty when
// limits.max_queued_queries are already running or waiting: answer 503.
struct Answered {
  std::shared_ptr<WebServer::State::Loaded> ix;  // the index the query ran on
  Expected<std::vector<QueryHit>> hits;
  FeatureMatrix performance;  // the take on the query skeleton (no rows: none)
};
std::optional<Answered> query_take(WebServer::State& s, const Take& take, const QuerySettings& settings,
                                   const ResultFilter& filter) {
  struct Count {
    std::atomic<std::size_t>& n;
    ~Count() { n.fetch_sub(1); }
  } count{s.queries};
  if (s.queries.fetch_add(1) >= s.options.limits.max_queued_queries) return std::nullopt;
  auto ix = s.current();
  std::lock_guard lock(s.query_mutex);
  FeatureMatrix performance;
  auto hits = filtered_query([&](int top) {
    QuerySettings asked = settings;
    asked.top = top;
    return run_take_query(ix->loaded, take, asked, &performance);
  }, filter, settings.top);
  return Answered{std::move(ix), std::move(hits), std::move(performance)};
}

// The hits for the page, each explained against the take on the query skeleton unless
// the body says "explain": false.
json page_hits(const Answered& answered, const QuerySettings& settings, bool explain) {
  if (!explain) return hits_json(*answered.hits);
  return explained_hits_json(answered.ix->loaded, answered.performance.rows() > 0 ? &answered.performance : nullptr,
                             *answered.hits, settings.threads);
}

void send_busy(const WebServer::State& s, httplib::Response& res) {
  send_error(res, 503, fmt::format("the server is busy with {} queries (the most it queues); try again in a moment",
                                   s.options.limits.max_queued_queries));
}

std::optional<BehaviorEntry> find_behavior(const WebServer::State::Loaded& ix, const std::string& id_text) {
  const auto id = std::stoll(id_text);
  for (const auto& b : ix.loaded.behaviors) {
    if (b.id == id) return b;
  }
  return std::nullopt;
}

// A trim's source frames [from, to) from the query string, inside the behaviour and
// at least two frames long; a usage error (400) saying what is wrong otherwise.
Expected<std::pair<int, int>> trim_span(const httplib::Request& req, const BehaviorEntry& b) {
  const auto frame = [&](const char* name, int fallback) -> Expected<int> {
    if (!req.has_param(name)) return fallback;
    const std::string text = req.get_param_value(name);
    if (text.empty() || text.size() > 9 || text.find_first_not_of("0123456789") != std::string::npos) {
      return make_error(ErrorKind::usage, "\"{}\" must be a source frame number, not '{}'", name, text);
    }
    return std::stoi(text);
  };
  auto from = frame("from", b.start_frame);
  if (!from) return from.take_error();
  auto to = frame("to", b.end_frame);
  if (!to) return to.take_error();
  if (*from < b.start_frame || *to > b.end_frame || *to - *from < 2) {
    return make_error(ErrorKind::usage,
                      "the trim {}-{} must lie inside the behaviour's source frames {}-{} and hold at least 2 frames",
                      *from, *to, b.start_frame, b.end_frame);
  }
  return std::pair{*from, *to};
}

json frame_json(const WebServer::State& s, const PuppetFrame& frame) {
  json angles = json::array();
  for (int a = 0; a < kPuppetAngleCount; ++a) angles.push_back(puppet_angle(frame.pose, a));
  const auto& q = frame.pose.torso;
  json joints = json::array();
  for (const float v : s.current()->poser.joints(frame.pose)) joints.push_back(rounded(v));
  return {{"seq", frame.seq}, {"t", frame.host_time_s}, {"source", frame.source},
          {"angles", angles}, {"torso", {q.w(), q.x(), q.y(), q.z()}}, {"joints", joints}};
}

// The attached puppet's session for the page's status line.
json device_json(const WebServer::State& s) {
  if (!s.device) return {{"attached", false}, {"state", "none"}, {"message", "no device (serve --device PORT --calib FILE)"}};
  const DeviceStatus st = s.device->status();
  json hello = nullptr;
  if (st.hello) {
    const auto& h = *st.hello;
    hello = {{"name", std::string(h.name, strnlen(h.name, sizeof h.name))},
             {"id", h.device_id},
             {"firmware", fmt::format("{}.{}.{}", h.firmware_version[0], h.firmware_version[1], h.firmware_version[2])},
             {"protocol", h.protocol_version},
             {"rate_hz", h.rate_hz},
             {"imu", (h.flags & PUPPET_FLAG_IMU_PRESENT) != 0}};
  }
  return {{"attached", true},          {"port", s.device_port},
          {"state", to_string(st.state)}, {"message", st.message},
          {"hello", hello},            {"frames", st.frames},
          {"dropped", st.decoder.dropped_frames}, {"bad_frames", st.decoder.bad_frames},
          {"untrusted", st.untrusted}, {"reconnects", st.reconnects}};
}

template <class F>
httplib::Server::Handler with_body(WebServer::State& s, F handler) {
  return [&s, handler](const httplib::Request& req, httplib::Response& res) {
    auto body = parse_json_body(req.body);
    if (!body) return send_error(res, body.error());
    handler(s, *body, res);
  };
}

}  // namespace

void register_api(WebServer::State& state) {
  auto& http = state.http;
  WebServer::State& s = state;

  http.Get("/api/info", [&s](const httplib::Request&, httplib::Response& res) {
    // Only what this index can answer, and the defaults every query starts from.
    const auto ix = s.current();
    json methods = answerable_methods(ix->loaded);
    json index = {{"loaded_at", ix->loaded_at}};
    {
      std::lock_guard lock(s.loaded_mutex);
      if (!s.reload_error.empty()) index["reload_error"] = s.reload_error;
    }
    json limbs = json::array();
    for (int l = 0; l < kLimbCount; ++l) limbs.push_back(std::string(limb_name(static_cast<Limb>(l))));
    send_json(res, {{"behaviors", ix->loaded.behaviors.size()}, {"feature_fps", ix->loaded.feature_fps},
                    {"index", index},
                    {"methods", methods}, {"defaults", query_settings_json(QuerySettings{})},
                    {"limbs", limbs}, {"joints", joint_names()},
                    {"bones", bones()}, {"max_upload_bytes", s.options.max_upload_bytes},
                    {"live_rate_hz", s.options.live_rate_hz}, {"now_s", host_now_s()}});
  });

  http.Get("/api/device", [&s](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    // The name and message carry the device's own bytes: never let them break the JSON.
    res.set_content(dump_json(device_json(s)), "application/json");
  });

  http.Get("/api/behaviors", [&s](const httplib::Request&, httplib::Response& res) {
    json out = json::array();
    for (const auto& b : s.current()->loaded.behaviors) out.push_back(behavior_json(b));
    send_json(res, out);
  });

  http.Get(R"(/api/behaviors/(\d{1,15})/joints)", [&s](const httplib::Request& req, httplib::Response& res) {
    const auto ix = s.current();
    const auto behavior = find_behavior(*ix, req.matches[1]);
    if (!behavior) return send_error(res, 404, "no behaviour with that id in the index");
    std::shared_ptr<const std::string> body;
    {
      std::lock_guard lock(ix->index_mutex);
      if (const auto it = ix->previews.find(behavior->id); it != ix->previews.end()) body = it->second;
    }
    if (!body) {
      Expected<BehaviorData> data = Error{};
      {
        std::lock_guard lock(ix->index_mutex);
        data = ix->index.behavior_data(behavior->id);
      }
      if (!data) return send_error(res, data.error());
      std::string text = joints_json(data->features, ix->loaded.feature_fps);
      text.pop_back();  // '}': the behaviour and its root path go in too
      text += ",\"behavior\":" + dump_json(behavior_json(*behavior));
      // Where the body goes (walks travel); without its source clip the preview
      // stays in place rather than failing.
      Expected<Eigen::MatrixX4f> root = make_error(ErrorKind::internal, "no root path");
      {
        std::lock_guard lock(ix->index_mutex);
        root = behavior_root_path(ix->loaded, ix->index, behavior->id, static_cast<int>(data->features.rows()));
      }
      if (root) {
        text += ",\"root\":[";
        for (Eigen::Index f = 0; f < root->rows(); ++f) {
          text += fmt::format("{}[{:.3f},{:.3f},{:.3f},{:.4f}]", f == 0 ? "" : ",", (*root)(f, 0), (*root)(f, 1),
                              (*root)(f, 2), (*root)(f, 3));
        }
        text += "]";
      } else {
        text += ",\"root_error\":" + dump_json(root.error().describe());
      }
      text += "}";
      body = std::make_shared<const std::string>(std::move(text));
      std::lock_guard lock(ix->index_mutex);
      if (ix->previews.size() >= kPreviewCacheSize) ix->previews.erase(ix->previews.begin());
      ix->previews.emplace(behavior->id, body);
    }
    res.set_content(*body, "application/json");
  });

  // Only behaviours of the index, by id: no path ever comes from the request.
  http.Get(R"(/api/behaviors/(\d{1,15})/bvh)", [&s](const httplib::Request& req, httplib::Response& res) {
    const auto ix = s.current();
    const auto behavior = find_behavior(*ix, req.matches[1]);
    if (!behavior) return send_error(res, 404, "no behaviour with that id in the index");
    // ?format=bvh (default), fbx or glb: as `puppetsearch export --format`.
    const std::string format_name = req.has_param("format") ? req.get_param_value("format") : "bvh";
    const auto format = parse_motion_format(format_name);
    if (!format || *format == MotionFormat::gltf) {
      return send_error(res, 400, "format must be bvh, fbx or glb");
    }
    // The same cut and file name as `puppetsearch export` (app/export.hpp).
    Expected<std::vector<ExportedBehavior>> exported = make_error(ErrorKind::internal, "not exported");
    {
      std::lock_guard lock(ix->index_mutex);
      exported = export_behaviors(ix->index, {behavior->id}, {}, *format);
    }
    if (!exported) return send_error(res, exported.error());
    const ExportedBehavior& out = exported->front();
    // ?from=F&to=T: source frames [F, T) inside the behaviour (trim handles).
    if (req.has_param("from") || req.has_param("to")) {
      auto span = trim_span(req, out.behavior);
      if (!span) return send_error(res, span.error());
      auto cut = slice(out.clip, span->first - out.behavior.start_frame, span->second - out.behavior.start_frame);
      if (!cut) return send_error(res, cut.error());
      BehaviorEntry trimmed = out.behavior;
      trimmed.start_frame = span->first;
      trimmed.end_frame = span->second;
      auto bytes = format_motion(*cut, *format);
      if (!bytes) return send_error(res, bytes.error());
      res.set_header("Content-Disposition",
                     fmt::format("attachment; filename=\"{}\"", export_file_name(trimmed, *format)));
      return res.set_content(*bytes, "application/octet-stream");
    }
    auto bytes = format_motion(out.clip, *format);
    if (!bytes) return send_error(res, bytes.error());
    res.set_header("Content-Disposition", fmt::format("attachment; filename=\"{}\"", out.file_name));
    res.set_content(*bytes, "application/octet-stream");
  });

  http.Post("/api/query", with_body(s, [](WebServer::State& st, const json& body, httplib::Response& res) {
    const auto started = std::chrono::steady_clock::now();
    auto settings = query_settings_from_json(body);
    if (!settings) return send_error(res, settings.error());
    auto filter = body_filter(body);
    if (!filter) return send_error(res, filter.error());
    auto explain = body_explain(body);
    if (!explain) return send_error(res, explain.error());
    auto take = body_take(body);
    if (!take) return send_error(res, take.error());
    auto queried = query_take(st, *take, *settings, *filter);
    if (!queried) return send_busy(st, res);
    if (!queried->hits) return send_error(res, queried->hits.error());
    res.set_header("Server-Timing", fmt::format("query;dur={:.1f}",
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count()));
    send_json(res, page_hits(*queried, *settings, *explain));
  }));

  http.Post("/api/take/joints", with_body(s, [](WebServer::State& st, const json& body, httplib::Response& res) {
    auto take = body_take(body);
    if (!take) return send_error(res, take.error());
    const auto ix = st.current();
    auto joints = ix->poser.take_joints(*take, ix->loaded.feature_fps);
    if (!joints) return send_error(res, joints.error());
    res.set_content(joints_json(*joints, ix->loaded.feature_fps), "application/json");
  }));

  http.Post("/api/live/frames", with_body(s, [](WebServer::State& st, const json& body, httplib::Response& res) {
    auto poses = body_frames(body);
    if (!poses) return send_error(res, poses.error());
    std::uint64_t seq = 0;
    for (const auto& pose : *poses) seq = st.hub.push(PuppetFrame{0, host_now_s(), "virtual", pose});
    send_json(res, {{"seq", seq}, {"t", host_now_s()}});
  }));

  http.Post("/api/live/play", with_body(s, [](WebServer::State& st, const json& body, httplib::Response& res) {
    auto take = body_take(body);
    if (!take) return send_error(res, take.error());
    const double start = host_now_s();
    if (auto played = st.player.play(*take, st.options.live_rate_hz); !played) {
      return send_error(res, played.error());
    }
    send_json(res, {{"samples", take->samples()}, {"start_s", start},
                    {"duration_s", take->times_s.back() - take->times_s.front()}});
  }));

  http.Post("/api/live/stop", with_body(s, [](WebServer::State& st, const json&, httplib::Response& res) {
    st.player.stop();
    send_json(res, {{"stopped", true}});
  }));

  // The live frames from from_s to to_s (host seconds; default: the last `seconds`).
  http.Post("/api/live/query", with_body(s, [](WebServer::State& st, const json& body, httplib::Response& res) {
    const auto started = std::chrono::steady_clock::now();
    auto settings = query_settings_from_json(body);
    if (!settings) return send_error(res, settings.error());
    auto filter = body_filter(body);
    if (!filter) return send_error(res, filter.error());
    auto explain = body_explain(body);
    if (!explain) return send_error(res, explain.error());
    auto range = body_time_range(body, host_now_s());
    if (!range) return send_error(res, range.error());
    auto take = take_from_frames(st.hub.between(range->from_s, range->to_s));
    if (!take) return send_error(res, take.error());
    auto queried = query_take(st, *take, *settings, *filter);
    if (!queried) return send_busy(st, res);
    if (!queried->hits) return send_error(res, queried->hits.error());
    json results = page_hits(*queried, *settings, *explain);
    const double elapsed_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
    send_json(res, {{"frames", take->samples()}, {"duration_s", take->times_s.back()},
                    {"elapsed_ms", elapsed_ms}, {"results", std::move(results)}});
  }));

  // The live frames from from_s to to_s as a take file: save a performance.
  http.Post("/api/live/take", with_body(s, [](WebServer::State& st, const json& body, httplib::Response& res) {
    auto range = body_time_range(body, host_now_s());
    if (!range) return send_error(res, range.error());
    auto take = take_from_frames(st.hub.between(range->from_s, range->to_s));
    if (!take) return send_error(res, take.error());
    if (auto fits = check_query_duration(*take); !fits) return send_error(res, fits.error());
    send_json(res, {{"take", format_take(*take)}, {"samples", take->samples()},
                    {"duration_s", take->times_s.back() - take->times_s.front()}});
  }));

  // A performance made on the page (timed poses) as a take file, written by the one
  // take writer, to play, query or save.
  http.Post("/api/take/format", with_body(s, [](WebServer::State&, const json& body, httplib::Response& res) {
    auto take = body_timed_frames(body);
    if (!take) return send_error(res, take.error());
    send_json(res, {{"take", format_take(*take)}, {"samples", take->samples()},
                    {"duration_s", take->times_s.back() - take->times_s.front()}});
  }));

  // Server-sent events: one "frame" event per live frame, from the newest one on.
  http.Get("/api/live/stream", [&s](const httplib::Request&, httplib::Response& res) {
    // Each stream holds a worker for as long as it is open.
    if (s.streams.fetch_add(1) >= s.options.limits.max_streams) {
      s.streams.fetch_sub(1);
      return send_error(res, 503, fmt::format("already {} live streams open (the most served at once); close "
                                              "another page first", s.options.limits.max_streams));
    }
    auto last = std::make_shared<std::uint64_t>(0);
    if (const auto latest = s.hub.latest()) *last = latest->seq - 1;
    res.set_header("Cache-Control", "no-cache");
    res.set_chunked_content_provider("text/event-stream", [&s, last](std::size_t, httplib::DataSink& sink) {
      const auto frames = s.hub.wait_after(*last, std::chrono::milliseconds(500));
      if (s.hub.closed()) {
        sink.done();
        return true;
      }
      std::string out;
      for (const auto& frame : frames) {
        out += "event: frame\ndata: " + dump_json(frame_json(s, frame)) + "\n\n";
        *last = frame.seq;
      }
      if (out.empty()) out = ": idle\n\n";
      return sink.write(out.data(), out.size());
    }, [&s](bool) { s.streams.fetch_sub(1); });
  });
}

void send_json(httplib::Response& response, const json& body) {
  response.set_content(dump_json(body), "application/json");
}

void send_error(httplib::Response& response, int status, const std::string& message) {
  response.status = status;
  send_json(response, {{"error", message}});
}

void send_error(httplib::Response& response, const Error& error) {
  const int status = error.kind == ErrorKind::usage || error.kind == ErrorKind::bad_input ? 400
                     : error.kind == ErrorKind::unsupported                            ? 422
                                                                                       : 500;
  send_error(response, status, error.describe());
}

std::string joints_json(const FeatureMatrix& positions, double fps) {
  std::string out = fmt::format(R"({{"fps":{},"joints":{},"bones":{},"frames":[)", fps,
                                joint_names().dump(), bones().dump());
  auto sink = std::back_inserter(out);
  for (Eigen::Index f = 0; f < positions.rows(); ++f) {
    out += f == 0 ? "[" : ",[";
    for (Eigen::Index c = 0; c < positions.cols(); ++c) {
      // Millimetres; "-0.000" written as "0.000".
      const float v = std::round(positions(f, c) * 1000.0f) / 1000.0f;
      if (c > 0) out += ',';
      fmt::format_to(sink, "{:.3f}", v == 0.0f ? 0.0f : v);
    }
    out += ']';
  }
  out += "]}";
  return out;
}

Expected<PoseToJoints> PoseToJoints::create(std::shared_ptr<const QuerySkeleton> skeleton) {
  if (!skeleton) return make_error(ErrorKind::usage, "the index has no human skeleton to show the puppet on");
  PoseToJoints out;
  out.skeleton_ = std::move(skeleton);
  return out;
}

std::array<float, kFeatureDims> PoseToJoints::joints(const PuppetPose& pose) const {
  std::array<float, kFeatureDims> out{};
  auto row = skeleton_->pose_features(std::span<const PuppetPose>(&pose, 1), 30.0);
  if (!row) return out;
  std::copy(row->data(), row->data() + kFeatureDims, out.begin());
  return out;
}

Expected<FeatureMatrix> PoseToJoints::take_joints(const Take& take, double fps) const {
  auto poses = resample_take(take, fps);
  if (!poses) return poses.take_error();
  return skeleton_->pose_features(*poses, fps);
}

}  // namespace ps::server
