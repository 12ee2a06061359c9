// What the page's results, previews, export and performances rest on, over loopback on
// real data (CMU subject 14): hits explained (quality, joint error, limbs), a filter by
// words, duration and format, root paths in previews (the walk of 14_06's jog travels),
// trimmed BVH export, and performances turned into take files.
#include <cmath>

#include "io/bvh.hpp"
#include "server/server_fixture.hpp"

namespace ps::server::test {
namespace {

using nlohmann::json;

TEST_F(ServerTest, HitsAreExplainedInPlainTerms) {
  const json list = behaviors();
  const json& b = list[5];
  auto res = post("/api/query", {{"take", take_text_of(b)}, {"top", 5}});
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const json hits = json::parse(res->body);
  ASSERT_EQ(hits.size(), 5u);
  for (const json& hit : hits) {
    EXPECT_EQ(hit["stem"], std::filesystem::path(hit["clip"].get<std::string>()).stem().string());
    EXPECT_EQ(hit["format"], "amc");
    const int quality = hit["quality"].get<int>();
    EXPECT_GE(quality, 0);
    EXPECT_LE(quality, 100);
    EXPECT_EQ(quality, static_cast<int>(std::lround(100 * std::exp(-hit["mean_error_m"].get<double>() / 0.15))));
    ASSERT_EQ(hit["limbs"].size(), 5u);
    double most = 0;
    for (const json& limb : hit["limbs"]) {
      EXPECT_GE(limb["error_m"].get<double>(), 0);
      most = std::max(most, limb["moved"].get<double>());
    }
    EXPECT_NEAR(most, 1.0, 1e-3);
  }
  // The take reproduces behaviour b: it is found, and it is the closest match of the five.
  const auto self = std::find_if(hits.begin(), hits.end(), [&](const json& h) { return h["id"] == b["id"]; });
  ASSERT_NE(self, hits.end());
  for (const json& hit : hits) EXPECT_LE((*self)["mean_error_m"].get<double>(), hit["mean_error_m"].get<double>() + 1e-9);
  EXPECT_GT((*self)["quality"].get<int>(), 50) << "a retargeted copy is a close match";
  // Without the explanation (the page's queries while it records): the same ranking.
  auto quick = post("/api/query", {{"take", take_text_of(b)}, {"top", 5}, {"explain", false}});
  ASSERT_TRUE(quick);
  const json plain = json::parse(quick->body);
  ASSERT_EQ(plain.size(), hits.size());
  for (std::size_t i = 0; i < plain.size(); ++i) {
    EXPECT_EQ(plain[i]["id"], hits[i]["id"]);
    EXPECT_FALSE(plain[i].contains("quality"));
  }
  auto bad = post("/api/query", {{"take", take_text_of(b)}, {"explain", "yes"}});
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
}

TEST_F(ServerTest, FilterNarrowsTheRankingByWordsDurationAndFormat) {
  const json list = behaviors();
  const std::string take = take_text_of(list[5]);
  auto res = post("/api/query", {{"take", take}, {"top", 5}, {"filter", {{"text", "JOG"}}}});
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const json jog = json::parse(res->body);
  ASSERT_FALSE(jog.empty());
  for (std::size_t i = 0; i < jog.size(); ++i) {
    EXPECT_NE(jog[i]["description"].get<std::string>().find("jog"), std::string::npos);
    EXPECT_EQ(jog[i]["rank"].get<int>(), static_cast<int>(i) + 1);
  }
  // Words that no behaviour holds together: nothing, and no error.
  auto none = post("/api/query", {{"take", take}, {"filter", {{"text", "jog zebra"}}}});
  ASSERT_TRUE(none);
  ASSERT_EQ(none->status, 200);
  EXPECT_TRUE(json::parse(none->body).empty());
  // Duration: only behaviours of 2 to 4 s, still best first.
  auto timed = post("/api/query", {{"take", take}, {"top", 8}, {"filter", {{"min_s", 2.0}, {"max_s", 4.0}}}});
  ASSERT_TRUE(timed);
  const json within = json::parse(timed->body);
  ASSERT_FALSE(within.empty());
  for (std::size_t i = 0; i < within.size(); ++i) {
    EXPECT_GE(within[i]["duration_s"].get<double>(), 2.0);
    EXPECT_LE(within[i]["duration_s"].get<double>(), 4.0);
    if (i > 0) {
      EXPECT_GE(within[i - 1]["score"].get<double>(), within[i]["score"].get<double>());
    }
  }
  auto bvh_only = post("/api/query", {{"take", take}, {"filter", {{"source", "bvh"}}}});
  ASSERT_TRUE(bvh_only);
  EXPECT_TRUE(json::parse(bvh_only->body).empty()) << "this index holds AMC clips only";
  for (const json& bad : {json{{"filter", 5}}, json{{"filter", {{"min_s", -1}}}},
                          json{{"filter", {{"min_s", 5}, {"max_s", 1}}}}, json{{"filter", {{"text", 7}}}}}) {
    json body = bad;
    body["take"] = take;
    auto r = post("/api/query", body);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << bad.dump();
    EXPECT_NE(json::parse(r->body)["error"].get<std::string>().find("filter"), std::string::npos) << r->body;
  }
}

TEST_F(ServerTest, PreviewsCarryTheRootPath) {
  for (const json& b : behaviors()) {
    auto res = client().Get(("/api/behaviors/" + std::to_string(b["id"].get<int>()) + "/joints").c_str());
    ASSERT_TRUE(res);
    const json preview = json::parse(res->body);
    ASSERT_TRUE(preview.contains("root")) << res->body.substr(0, 300);
    const json& root = preview["root"];
    ASSERT_EQ(root.size(), preview["frames"].size());
    // Starts at the origin facing +Z, the pelvis about a metre above the lowest foot.
    EXPECT_NEAR(root[0][0].get<double>(), 0, 1e-3);
    EXPECT_NEAR(root[0][2].get<double>(), 0, 1e-3);
    EXPECT_NEAR(root[0][3].get<double>(), 0, 1e-3);
    EXPECT_GT(root[0][1].get<double>(), 0.6);
    EXPECT_LT(root[0][1].get<double>(), 1.3);
    for (const json& r : root) {
      EXPECT_LT(std::abs(r[3].get<double>()), 3.1416);
      EXPECT_LT(std::hypot(r[0].get<double>(), r[2].get<double>()), 10.0) << "inside the capture room";
    }
  }
  // That walks travel is tests/app/preview_test.cpp's.
}

TEST_F(ServerTest, TrimmedExportIsTheSpanAskedFor) {
  const json b = behaviors()[2];
  const int start = b["start_frame"].get<int>(), end = b["end_frame"].get<int>();
  const std::string base = "/api/behaviors/" + std::to_string(b["id"].get<int>()) + "/bvh";
  const int from = start + 10, to = start + (end - start) / 2;
  auto res = client().Get((base + "?from=" + std::to_string(from) + "&to=" + std::to_string(to)).c_str());
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const std::string stem = std::filesystem::path(b["clip"].get<std::string>()).stem().string();
  EXPECT_EQ(res->get_header_value("Content-Disposition"),
            "attachment; filename=\"" + stem + "_" + std::to_string(from) + "-" + std::to_string(to) + ".bvh\"");
  auto clip = parse_bvh(res->body, "trimmed.bvh");
  ASSERT_TRUE(clip) << clip.error().describe();
  EXPECT_EQ(clip->frames, to - from);
  for (const std::string& query : {"?from=" + std::to_string(start - 1), "?to=" + std::to_string(end + 1),
                                  "?from=" + std::to_string(start + 5) + "&to=" + std::to_string(start + 6),
                                  std::string("?from=abc"), std::string("?from=-3")}) {
    auto bad = client().Get((base + query).c_str());
    ASSERT_TRUE(bad);
    EXPECT_EQ(bad->status, 400) << query << ": " << bad->body;
  }
}

TEST_F(ServerTest, PerformancesBecomeTakeFiles) {
  // Timed poses (the page's keyframes played back) -> the take writer's text.
  json frames = json::array();
  for (int k = 0; k < 61; ++k) {
    json angles = json::array();
    for (int a = 0; a < 14; ++a) angles.push_back(a == 0 ? -75.0 + 100.0 * std::sin(0.1 * k) : 0.0);
    frames.push_back({{"t", k / 60.0}, {"angles", angles}, {"torso", {1, 0, 0, 0}}});
  }
  auto res = post("/api/take/format", {{"frames", frames}});
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const json made = json::parse(res->body);
  auto take = parse_take(made["take"].get<std::string>(), "made.take.csv");
  ASSERT_TRUE(take) << take.error().describe();
  ASSERT_EQ(take->samples(), 61);
  EXPECT_NEAR(take->times_s.back(), 1.0, 1e-9);
  EXPECT_NEAR(take->poses[10].l_shoulder_abd, -75.0 + 100.0 * std::sin(1.0), 1e-6);
  // It plays and queries like an upload.
  auto query = post("/api/query", {{"take", made["take"]}, {"top", 3}});
  ASSERT_TRUE(query);
  EXPECT_EQ(query->status, 200) << query->body;
  json backwards = frames;
  backwards[5]["t"] = 0.0;
  auto bad = post("/api/take/format", {{"frames", backwards}});
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(bad->body.find("frames[5].t"), std::string::npos) << bad->body;

  // The live frames as a take: post a few, then ask for them back.
  const double from = json::parse(client().Get("/api/info")->body)["now_s"].get<double>();
  for (int k = 0; k < 5; ++k) {
    auto posted = post("/api/live/frames", {{"frames", json::array({frames[static_cast<std::size_t>(k * 10)]})}});
    ASSERT_TRUE(posted);
    ASSERT_EQ(posted->status, 200) << posted->body;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const double to = json::parse(client().Get("/api/info")->body)["now_s"].get<double>();
  auto live = post("/api/live/take", {{"from_s", from}, {"to_s", to}});
  ASSERT_TRUE(live);
  ASSERT_EQ(live->status, 200) << live->body;
  auto saved = parse_take(json::parse(live->body)["take"].get<std::string>(), "live.take.csv");
  ASSERT_TRUE(saved) << saved.error().describe();
  EXPECT_EQ(saved->samples(), 5);
  EXPECT_NEAR(saved->poses[2].l_shoulder_abd, frames[20]["angles"][0].get<double>(), 1e-6);
}

}  // namespace
}  // namespace ps::server::test
