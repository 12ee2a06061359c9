// Hostile bodies over HTTP: invalid UTF-8, wrong types and a take far longer than any
// performance are answered with 400 and a message (once 500, or a minute of CPU), and
// an index holding bytes that are not UTF-8 still answers.
#include <sqlite3.h>

#include "cli/run_cli.hpp"
#include "server/server_fixture.hpp"

namespace ps::server::test {
namespace {

using nlohmann::json;

void expect_400(const httplib::Result& res, const std::string& needle) {
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 400) << res->body;
  const json body = json::parse(res->body);  // still JSON
  EXPECT_NE(body["error"].get<std::string>().find(needle), std::string::npos) << res->body;
}

TEST_F(ServerTest, InvalidUtf8AndWrongTypesAre400) {
  const auto post_raw = [](const std::string& path, const std::string& body) {
    return client().Post(path.c_str(), post_headers(), body, "application/json");
  };
  expect_400(post_raw("/api/query", "{\"take\": \"\xff\xfe\xfd\"}"), "not JSON");
  expect_400(post_raw("/api/take/joints", "{\"take\": \"t\", \"name\": \"\xc3\"}"), "not JSON");
  const std::string take = take_text_of(behaviors()[0]);
  expect_400(post("/api/query", {{"take", take}, {"name", 5}}), "\"name\"");
  expect_400(post("/api/query", {{"take", take}, {"top", 1e300}}), "top");
  expect_400(post("/api/query", {{"take", take}, {"jvh", "yes"}}), "jvh");
  expect_400(post("/api/live/query", {{"from_s", "then"}}), "from_s");
  expect_400(post("/api/live/frames", {{"frames", json::array({json{{"angles", 3}}})}}), "frames[0]");
}

TEST_F(ServerTest, TakesLongerThanTheQueryLimitAreRefusedQuickly) {
  Take take;
  take.times_s = {0.0, 1000.0};
  take.poses = {PuppetPose{}, PuppetPose{}};
  const json body = {{"take", format_take(take)}, {"name", "long.take.csv"}};
  const auto started = std::chrono::steady_clock::now();
  for (const char* path : {"/api/query", "/api/take/joints", "/api/live/play"}) {
    expect_400(post(path, body), "1000.0 s; a query may last at most 120 s");
  }
  // The take (0 s and 17,000 s) is past what a take file may hold at all.
  take.times_s = {0.0, 17000.0};
  const json longest = {{"take", format_take(take)}, {"name", "long.take.csv"}};
  for (const char* path : {"/api/query", "/api/take/joints", "/api/live/play"}) {
    expect_400(post(path, longest), "long.take.csv:3:1: time 17000 s is more than 3600 s after the first sample");
  }
  // Once 59 s of CPU for the query alone; a generous ceiling on a noisy machine.
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(10));
}

// The command line shares the limit: exit 3 with the take's duration and the limit.
TEST_F(ServerTest, QueryCommandRefusesALongTake) {
  Take take;
  take.times_s = {0.0, 1000.0};
  take.poses = {PuppetPose{}, PuppetPose{}};
  const auto file = dir_ / "long.take.csv";
  std::ofstream(file) << format_take(take);
  const auto run = ps::run("query --db " + (dir_ / "index.db").string() + " --take " + file.string());
  EXPECT_EQ(run.status, 3) << run.err;
  EXPECT_NE(run.err.find("long.take.csv: the take lasts 1000.0 s; a query may last at most 120 s"),
            std::string::npos) << run.err;
}

// An index whose description and clip path hold Latin-1 bytes (written straight into
// the file, as an older or foreign tool might have).
TEST(ServerLatin1, BehavioursAndQueriesStillAnswer) {
  const auto dir = std::filesystem::temp_directory_path() / ("ps_latin1_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "page");
  std::ofstream(dir / "page" / "index.html") << "%PUPPETSEARCH_TOKEN%";
  ImportSettings settings;
  settings.inputs = {ps::test::cmu("asf-amc/14/14_06.amc")};
  settings.db = dir / "index.db";
  auto report = run_import(settings, nullptr);
  ASSERT_TRUE(report) << report.error().describe();

  // The take comes from the clip before its path is spoiled.
  std::string take_text;
  {
    auto clip = read_motion(ps::test::cmu("asf-amc/14/14_06.amc"));
    ASSERT_TRUE(clip);
    auto part = slice(*clip, 0, 240);
    ASSERT_TRUE(part);
    auto take = take_from_human_clip(*part);
    ASSERT_TRUE(take);
    take_text = format_take(*take);
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "index.db").c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE behaviors SET description = 'caf' || X'e9' || ' au lait';"
                             "UPDATE clips SET path = path || X'e9ff';", nullptr, nullptr, nullptr),
            SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);

  ServeOptions options;
  options.db = dir / "index.db";
  options.static_dir = dir / "page";
  options.port = 0;
  auto server = WebServer::create(options);
  ASSERT_TRUE(server) << server.error().describe();
  ASSERT_TRUE((*server)->bind());
  std::thread thread([&] { EXPECT_TRUE((*server)->run()); });
  httplib::Client c("127.0.0.1", (*server)->port());
  c.set_read_timeout(30, 0);
  for (int i = 0; i < 200 && !c.Get("/api/info"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  auto list = c.Get("/api/behaviors");
  ASSERT_TRUE(list);
  EXPECT_EQ(list->status, 200) << list->body;
  const json behaviors = json::parse(list->body);
  ASSERT_FALSE(behaviors.empty());
  EXPECT_EQ(behaviors[0]["description"].get<std::string>(), "caf\xef\xbf\xbd au lait");

  const std::string origin = "http://127.0.0.1:" + std::to_string((*server)->port());
  auto hits = c.Post("/api/query", {{"Origin", origin}, {kTokenHeader, (*server)->token()}},
                     json{{"take", take_text}, {"top", 3}}.dump(), "application/json");
  ASSERT_TRUE(hits);
  EXPECT_EQ(hits->status, 200) << hits->body;
  EXPECT_EQ(json::parse(hits->body).size(), 3u);
  (*server)->stop();
  thread.join();
  server->reset();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ps::server::test
