// The JSON API over loopback on real data: behaviours, previews, BVH export, a query
// from an uploaded take (the library's ranking, query --json's objects), the
// retargeted take, and the live frames (posted, played, streamed and queried).
#include <atomic>

#include "app/query.hpp"
#include "io/assimp_reader.hpp"
#include "io/bvh.hpp"
#include "server/server_fixture.hpp"

namespace ps::server::test {
namespace {

using nlohmann::json;

TEST_F(ServerTest, BehavioursPreviewsAndBvhExport) {
  const json list = behaviors();
  ASSERT_GE(list.size(), 20u);  // subject 14's three trials
  const json& b = list[3];
  auto res = client().Get(("/api/behaviors/" + std::to_string(b["id"].get<int>()) + "/joints").c_str());
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  const json preview = json::parse(res->body);
  EXPECT_EQ(preview["fps"].get<double>(), 30.0);
  ASSERT_EQ(preview["joints"].size(), 14u);
  const double seconds = b["duration_s"].get<double>();
  EXPECT_NEAR(static_cast<double>(preview["frames"].size()), seconds * 30.0, 2.0);
  for (const auto& frame : preview["frames"]) ASSERT_EQ(frame.size(), 42u);
  for (const auto& bone : preview["bones"]) {
    EXPECT_LT(bone[0].get<int>(), 14);
    EXPECT_LT(bone[1].get<int>(), 14);
  }
  // Body-centred: the head is above the feet, by about a human height.
  const auto& f0 = preview["frames"][0];
  EXPECT_GT(f0[13 * 3 + 1].get<double>() - f0[11 * 3 + 1].get<double>(), 1.2);

  auto bvh = client().Get(("/api/behaviors/" + std::to_string(b["id"].get<int>()) + "/bvh").c_str());
  ASSERT_TRUE(bvh);
  ASSERT_EQ(bvh->status, 200);
  // Named as `puppetsearch export` names it: clip stem and span.
  const std::string name = std::filesystem::path(b["clip"].get<std::string>()).stem().string() + "_" +
                           std::to_string(b["start_frame"].get<int>()) + "-" +
                           std::to_string(b["end_frame"].get<int>()) + ".bvh";
  EXPECT_EQ(bvh->get_header_value("Content-Disposition"), "attachment; filename=\"" + name + "\"");
  auto clip = parse_bvh(bvh->body, "export.bvh");
  ASSERT_TRUE(clip) << clip.error().describe();
  EXPECT_EQ(clip->frames, b["end_frame"].get<int>() - b["start_frame"].get<int>());
  EXPECT_NEAR(clip->fps, b["fps"].get<double>(), 1e-6);

  // ?format=glb and fbx: the same frames through assimp, named .glb / .fbx; gltf (two
  // files) and unknown formats are refused.
  const std::string url = "/api/behaviors/" + std::to_string(b["id"].get<int>()) + "/bvh?format=";
  for (const std::string format : {"glb", "fbx"}) {
    auto file = client().Get((url + format).c_str());
    ASSERT_TRUE(file);
    ASSERT_EQ(file->status, 200) << file->body;
    const std::string stem = name.substr(0, name.size() - 4);
    EXPECT_EQ(file->get_header_value("Content-Disposition"), "attachment; filename=\"" + stem + "." + format + "\"");
    auto read = parse_assimp(file->body, "export." + format);
    ASSERT_TRUE(read) << read.error().describe();
    EXPECT_EQ(read->frames, clip->frames);
    EXPECT_EQ(read->joint_count(), clip->joint_count());
  }
  for (const std::string format : {"gltf", "obj"}) {
    auto refused = client().Get((url + format).c_str());
    ASSERT_TRUE(refused);
    EXPECT_EQ(refused->status, 400) << format;
  }
}

TEST_F(ServerTest, QueryFromAnUploadedTakeMatchesTheLibrary) {
  const json list = behaviors();
  const json& b = list[5];
  const std::string take = take_text_of(b);
  for (const std::string method : {"dspm-pca", "msm"}) {
    auto res = post("/api/query", {{"take", take}, {"method", method}, {"jvh", method == "dspm-pca"}, {"top", 5}});
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    const json hits = json::parse(res->body);
    ASSERT_EQ(hits.size(), 5u);
    for (const char* key : {"id", "score", "clip", "start_frame", "end_frame", "fps", "description", "rank"}) {
      EXPECT_TRUE(hits[0].contains(key)) << key;
    }
    // The same ranking as the library over the same index and take.
    auto index = Index::open(dir_ / "index.db", false);
    ASSERT_TRUE(index);
    auto loaded = load_index(*index, RetrievalSettings{});
    ASSERT_TRUE(loaded);
    const auto path = dir_ / "q.take.csv";
    ASSERT_TRUE(write_file_atomic(path, take));
    QuerySettings settings;
    settings.method = method;
    settings.jvh = method == "dspm-pca";
    settings.top = 5;
    auto expected = run_take_query(*loaded, path, settings);
    ASSERT_TRUE(expected);
    for (std::size_t i = 0; i < 5; ++i) {
      EXPECT_EQ(hits[i]["id"].get<std::int64_t>(), (*expected)[i].behavior.id) << method << " " << i;
      EXPECT_NEAR(hits[i]["score"].get<double>(), (*expected)[i].match.score, 1e-9);
    }
  }
  // Limbs re-rank: the arms-only query is a different question, with valid results.
  auto limbs = post("/api/query", {{"take", take}, {"limbs", "left_arm,right_arm"}});
  ASSERT_TRUE(limbs);
  EXPECT_EQ(limbs->status, 200) << limbs->body;
  EXPECT_EQ(json::parse(limbs->body).size(), 10u);
  // One skeleton in this index: one_skeleton ranks the same.
  auto grouped = post("/api/query", {{"take", take}, {"top", 5}});
  auto one = post("/api/query", {{"take", take}, {"top", 5}, {"one_skeleton", true}});
  ASSERT_TRUE(grouped && one);
  ASSERT_EQ(one->status, 200) << one->body;
  EXPECT_EQ(json::parse(one->body), json::parse(grouped->body));
  auto bad = post("/api/query", {{"take", take}, {"limbs", "tail"}});
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  auto method = post("/api/query", {{"take", take}, {"method", "nope"}});
  ASSERT_TRUE(method);
  EXPECT_EQ(method->status, 400);
}

TEST_F(ServerTest, TakeJointsAreTheRetargetedPose) {
  const json list = behaviors();
  const std::string take = take_text_of(list[2]);
  auto res = post("/api/take/joints", {{"take", take}});
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const json joints = json::parse(res->body);
  EXPECT_NEAR(static_cast<double>(joints["frames"].size()), list[2]["duration_s"].get<double>() * 30.0, 2.0);
  // A malformed take names the upload and the line.
  auto bad = post("/api/take/joints", {{"take", "time_s,nope\n0,1\n"}, {"name", "mine.take.csv"}});
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(bad->body.find("mine.take.csv"), std::string::npos) << bad->body;
}

// Reads "frame" events from the live stream until `wanted` arrived or time is up.
std::vector<json> stream_frames(int port, std::size_t wanted, std::atomic<bool>& ready) {
  std::vector<json> frames;
  std::string buffer;
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(10, 0);
  c.Get("/api/live/stream", [&](const char* data, std::size_t size) {
    ready = true;
    buffer.append(data, size);
    for (auto end = buffer.find("\n\n"); end != std::string::npos; end = buffer.find("\n\n")) {
      const std::string event = buffer.substr(0, end);
      buffer.erase(0, end + 2);
      const auto at = event.find("data: ");
      if (event.rfind("event: frame", 0) == 0 && at != std::string::npos) {
        frames.push_back(json::parse(event.substr(at + 6)));
      }
    }
    return frames.size() < wanted;
  });
  return frames;
}

TEST_F(ServerTest, LiveFramesArePostedStreamedPlayedAndQueried) {
  // The virtual puppet: posted frames come back on the stream with joints.
  std::atomic<bool> ready{false};
  std::vector<json> got;
  std::thread reader([&] { got = stream_frames(server_->port(), 3, ready); });
  while (!ready) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  json frames = json::array();
  for (const double abd : {0.0, 45.0, 90.0}) {
    json angles = json::array();
    for (int a = 0; a < 14; ++a) angles.push_back(a == 0 ? abd : 0.0);
    frames.push_back({{"angles", angles}, {"torso", {1, 0, 0, 0}}});
  }
  auto posted = post("/api/live/frames", {{"frames", frames}});
  ASSERT_TRUE(posted);
  ASSERT_EQ(posted->status, 200) << posted->body;
  reader.join();
  ASSERT_GE(got.size(), 3u);
  const json& last = got.back();
  EXPECT_EQ(last["source"], "virtual");
  EXPECT_EQ(last["angles"][0].get<double>(), 90.0);
  ASSERT_EQ(last["joints"].size(), 42u);
  // Left shoulder abducted 90 degrees: the left hand is well above the left shoulder.
  EXPECT_GT(last["joints"][5 * 3 + 1].get<double>() - last["joints"][1 * 3 + 1].get<double>(), 0.3);
  const json& rest = got[got.size() - 3];
  EXPECT_LT(std::abs(rest["joints"][5 * 3 + 1].get<double>() - rest["joints"][1 * 3 + 1].get<double>()), 0.1);

  // A take played in real time streams at the live rate and can be queried.
  const json list = behaviors();
  const json& b = list[7];
  const std::string take = take_text_of(b);
  auto played = post("/api/live/play", {{"take", take}});
  ASSERT_TRUE(played);
  ASSERT_EQ(played->status, 200) << played->body;
  const json play = json::parse(played->body);
  std::this_thread::sleep_for(std::chrono::duration<double>(play["duration_s"].get<double>() + 0.3));
  const double start = play["start_s"].get<double>();
  auto live = post("/api/live/query", {{"from_s", start}, {"to_s", start + play["duration_s"].get<double>() + 0.2},
                                       {"top", 3}});
  ASSERT_TRUE(live);
  ASSERT_EQ(live->status, 200) << live->body;
  const json result = json::parse(live->body);
  EXPECT_NEAR(result["frames"].get<double>(), play["duration_s"].get<double>() * 60.0, 10.0);
  ASSERT_EQ(result["results"].size(), 3u);
  // The take was made from behaviour b: it is among the best three (as for query --take).
  bool found = false;
  for (const auto& hit : result["results"]) found = found || hit["id"] == b["id"];
  EXPECT_TRUE(found) << result.dump();

  // No frames in the range is a clear error.
  auto empty = post("/api/live/query", {{"from_s", 1.0}, {"to_s", 2.0}});
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->status, 400);
  EXPECT_NE(empty->body.find("live frame"), std::string::npos);
}

}  // namespace
}  // namespace ps::server::test
