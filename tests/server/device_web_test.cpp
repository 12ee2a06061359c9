// `puppetsearch serve --device`: the programs end to end over loopback. `emulate`
// performs a take fitted to a CMU behaviour on a pty; `serve` reads it through its
// device session: the frames reach the live stream with the take's angles (within the
// calibration's quantisation), /api/device reports the connection and its loss, and a
// live query over the performance finds the behaviour. And the options' errors.
#include <algorithm>
#include <cctype>
#include <fstream>

#include "cli/run_cli.hpp"
#include "device/calibration.hpp"
#include "device/emulator.hpp"
#include "server/child_process.hpp"
#include "server/server_fixture.hpp"

namespace ps::server::test {
namespace {

using nlohmann::json;

constexpr double kLeadInS = 1.0;  // the emulator holds the first pose this long
constexpr double kRateHz = PUPPET_DEFAULT_RATE_HZ;

// Not the nominal one: offsets, gains and signs differ per pot, the sensor is tilted.
Calibration odd_calibration() {
  Calibration c;
  for (int i = 0; i < kPotCount; ++i) {
    auto& p = c.pots[static_cast<std::size_t>(i)];
    p.offset_raw = 7000 + 150.0 * i;
    p.gain_deg_per_count = 360.0 / PUPPET_POT_FULL_SCALE * (1.0 + 0.01 * i);
    p.sign = (i % 3 == 1) ? -1 : 1;
  }
  c.orientation_offset = Quat(Eigen::AngleAxisd(0.2, Vec3(1, 0, 0.5).normalized()));
  return c;
}

json get_json(int port, const char* path) {
  httplib::Client c("127.0.0.1", port);
  auto res = c.Get(path);
  if (!res || res->status != 200) return nullptr;
  return json::parse(res->body);
}

// Polls /api/device until `accept` holds (or 10 s pass); the last answer.
json wait_device(int port, const std::function<bool(const json&)>& accept) {
  json last;
  for (int k = 0; k < 500; ++k) {
    last = get_json(port, "/api/device");
    if (!last.is_null() && accept(last)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return last;
}

// "frame" events of the live stream until `seconds` have passed.
std::vector<json> stream_for(int port, double seconds) {
  std::vector<json> frames;
  std::string buffer;
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(5, 0);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  c.Get("/api/live/stream", [&](const char* data, std::size_t size) {
    buffer.append(data, size);
    for (auto end = buffer.find("\n\n"); end != std::string::npos; end = buffer.find("\n\n")) {
      const std::string event = buffer.substr(0, end);
      buffer.erase(0, end + 2);
      const auto at = event.find("data: ");
      if (event.rfind("event: frame", 0) == 0 && at != std::string::npos) {
        frames.push_back(json::parse(event.substr(at + 6)));
      }
    }
    return std::chrono::steady_clock::now() < until;
  });
  return frames;
}

TEST_F(ServerTest, ServeWithAnEmulatedPuppetStreamsAndQueriesItsFrames) {
  // A behaviour of 2 to 4 s, fitted onto the puppet; the emulator performs it once.
  const json list = behaviors();
  json b;
  for (const auto& item : list) {
    const double d = item["duration_s"].get<double>();
    if (d >= 2.0 && d <= 4.0) {
      b = item;
      break;
    }
  }
  ASSERT_FALSE(b.is_null()) << "no behaviour of 2 to 4 s in subject 14";
  const auto take_path = dir_ / "device.take.csv";
  const auto calib_path = dir_ / "device.calib.json";
  const std::string link = (dir_ / "puppet").string();
  {
    std::ofstream(take_path) << take_text_of(b);
  }
  const auto take = read_take(take_path);
  ASSERT_TRUE(take) << take.error().describe();
  const Calibration calib = odd_calibration();
  ASSERT_TRUE(write_calibration(calib, calib_path));

  ChildProcess emulator(PUPPETSEARCH_CLI, {"emulate", "--take", take_path.string(), "--calib", calib_path.string(),
                                           "--link", link, "--lead-in", std::to_string(kLeadInS)});
  ASSERT_TRUE(emulator.wait_for_output(link + "\n", std::chrono::seconds(10))) << emulator.output();
  ChildProcess serve(PUPPETSEARCH_CLI, {"serve", "--db", (dir_ / "index.db").string(), "--web",
                                        (dir_ / "page").string(), "--port", "0", "--device", link, "--calib",
                                        calib_path.string()});
  ASSERT_TRUE(serve.wait_for_output("/\n", std::chrono::seconds(30))) << serve.output();
  const std::string said = serve.output();
  const std::string url_start = "http://127.0.0.1:";
  const auto at = said.find(url_start);
  ASSERT_NE(at, std::string::npos) << said;
  const int port = std::stoi(said.substr(at + url_start.size()));

  // Once connected, the stream from the first frames on: the lead-in, the whole take,
  // a moment still (the emulator's lead-in starts with the session's START).
  const json connected = wait_device(port, [](const json& d) { return d["state"] == "connected"; });
  ASSERT_EQ(connected["state"], "connected") << connected.dump() << serve.output();
  const auto frames = stream_for(port, kLeadInS + take->times_s.back() + 0.5);
  ASSERT_GT(frames.size(), static_cast<std::size_t>(kRateHz * take->times_s.back())) << serve.output();
  for (const auto& f : frames) ASSERT_EQ(f["source"], "device");

  // Frame k of the device is the take at k / rate - lead-in: find the stream's first
  // k; then every frame's angles are the take's within half a count of its pot.
  auto expected = [&](int k) { return take_pose_at(*take, k / kRateHz - kLeadInS); };
  auto worst_counts = [&](int first, double give_up) {
    double worst = 0;
    for (std::size_t i = 0; i < frames.size() && worst < give_up; ++i) {
      const PuppetPose want = expected(first + static_cast<int>(i));
      for (int a = 0; a < kPotCount; ++a) {
        worst = std::max(worst, std::abs(frames[i]["angles"][a].get<double>() - puppet_angle(want, a)) /
                                    calib.pots[a].gain_deg_per_count);
      }
    }
    return worst;
  };
  int first = -1;
  double best = 1e9;
  for (int k = 0; k < static_cast<int>(2 * kLeadInS * kRateHz); ++k) {
    if (const double w = worst_counts(k, best); w < best) best = w, first = k;
  }
  EXPECT_LE(best, 0.5 + 1e-6) << "in counts, the stream starting at device frame " << first;
  double torso_error = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto& q = frames[i]["torso"];
    const Quat got(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
    torso_error = std::max(torso_error, got.angularDistance(expected(first + static_cast<int>(i)).torso));
  }
  EXPECT_LT(torso_error, 4.0 / PUPPET_QUAT_SCALE);
  // Host times follow the device's clock (within the pty's and the scheduler's jitter).
  const double span = frames.back()["t"].get<double>() - frames.front()["t"].get<double>();
  EXPECT_NEAR(span, static_cast<double>(frames.size() - 1) / kRateHz, 0.15);

  // Connected, with the emulator's HELLO and nothing lost.
  const json device = wait_device(port, [](const json& d) { return d["state"] == "connected"; });
  EXPECT_EQ(device["attached"], true) << device.dump();
  EXPECT_EQ(device["state"], "connected") << device.dump();
  EXPECT_EQ(device["port"], link);
  EXPECT_EQ(device["hello"]["name"], "emulated puppet") << device.dump();
  const std::string firmware = device["hello"]["firmware"].get<std::string>();
  EXPECT_EQ(std::count(firmware.begin(), firmware.end(), '.'), 2) << firmware;
  EXPECT_TRUE(std::isdigit(static_cast<unsigned char>(firmware.front())) &&
              std::isdigit(static_cast<unsigned char>(firmware.back()))) << firmware;
  EXPECT_EQ(device["hello"]["rate_hz"], static_cast<int>(kRateHz));
  EXPECT_GE(device["frames"].get<std::size_t>(), frames.size());
  EXPECT_EQ(device["dropped"], 0);
  EXPECT_EQ(device["bad_frames"], 0);
  EXPECT_EQ(device["reconnects"], 0);

  // The performance, from the stream's own times, ranks its behaviour in the top 3.
  const int start = static_cast<int>(kLeadInS * kRateHz) - first;
  ASSERT_GE(start, 0) << "the stream started after the take did";
  const double from_s = frames[static_cast<std::size_t>(start)]["t"].get<double>();
  httplib::Client c("127.0.0.1", port);
  const auto page = c.Get("/");
  ASSERT_TRUE(page);
  const std::string token_start = "ps-token\" content=\"";
  const auto token_at = page->body.find(token_start);
  ASSERT_NE(token_at, std::string::npos) << page->body;
  const auto token_from = token_at + token_start.size();
  const std::string token = page->body.substr(token_from, page->body.find('"', token_from) - token_from);
  const httplib::Headers headers{{"Origin", "http://127.0.0.1:" + std::to_string(port)},
                                 {kTokenHeader, token}};
  auto live = c.Post("/api/live/query", headers,
                     json{{"from_s", from_s}, {"to_s", from_s + take->times_s.back()}, {"top", 3}}.dump(),
                     "application/json");
  ASSERT_TRUE(live);
  ASSERT_EQ(live->status, 200) << live->body;
  const json result = json::parse(live->body);
  EXPECT_NEAR(result["frames"].get<double>(), take->times_s.back() * kRateHz, 3.0);
  bool found = false;
  for (const auto& hit : result["results"]) found = found || hit["id"] == b["id"];
  EXPECT_TRUE(found) << "behaviour " << b["id"] << " not in " << result["results"].dump();

  // The puppet goes away: the page hears of it; serve still stops cleanly.
  const int emulator_status = emulator.stop(SIGTERM);
  EXPECT_TRUE(WIFEXITED(emulator_status) && WEXITSTATUS(emulator_status) == 0) << emulator.output();
  const json lost = wait_device(port, [](const json& d) { return d["state"] != "connected"; });
  EXPECT_NE(lost["state"], "connected") << lost.dump();
  EXPECT_TRUE(lost["hello"].is_null()) << lost.dump();
  const int serve_status = serve.stop(SIGINT);
  EXPECT_TRUE(WIFEXITED(serve_status) && WEXITSTATUS(serve_status) == 0) << serve_status << serve.output();
}

TEST_F(ServerTest, ServeDeviceOptionErrorsAreClear) {
  const std::string db = " --db " + (dir_ / "index.db").string() + " --web " + (dir_ / "page").string() + " --port 0";
  auto r = run("serve" + db + " --device " + (dir_ / "nowhere").string());
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--calib"), std::string::npos) << r.err;
  r = run("serve" + db + " --calib " + (dir_ / "calib.json").string());
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--device"), std::string::npos) << r.err;
  r = run("serve" + db + " --device " + (dir_ / "nowhere").string() + " --calib " + (dir_ / "absent.json").string());
  EXPECT_EQ(r.status, 4) << r.err;
  EXPECT_NE(r.err.find("absent.json"), std::string::npos) << r.err;
  const auto bad = dir_ / "bad.calib.json";
  std::ofstream(bad) << "{\"format\": \"puppetsearch-calibration\", \"version\": 1, \"pots\": []}\n";
  r = run("serve" + db + " --device " + (dir_ / "nowhere").string() + " --calib " + bad.string());
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find("bad.calib.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("pots"), std::string::npos) << r.err;
}

TEST_F(ServerTest, DeviceStatusWithoutAPuppetSaysSo) {
  const json d = get_json(server_->port(), "/api/device");
  ASSERT_FALSE(d.is_null());
  EXPECT_EQ(d["attached"], false);
  EXPECT_EQ(d["state"], "none");
  EXPECT_NE(d["message"].get<std::string>().find("--device"), std::string::npos);
}

}  // namespace
}  // namespace ps::server::test
