// `import --rebuild` while the server runs: the server notices the new file and
// answers from it; a file that cannot be loaded keeps the old index, and says so.
#include "server/server_fixture.hpp"

namespace ps::server::test {
namespace {

using nlohmann::json;

TEST(ServerReload, ARebuiltIndexIsServedWithinSeconds) {
  const auto dir = std::filesystem::temp_directory_path() / ("ps_reload_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "page");
  std::ofstream(dir / "page" / "index.html") << "%PUPPETSEARCH_TOKEN%";
  ImportSettings settings;
  settings.inputs = {ps::test::cmu("asf-amc/14/14_06.amc")};
  settings.db = dir / "index.db";
  ASSERT_TRUE(run_import(settings, nullptr));

  ServeOptions options;
  options.db = dir / "index.db";
  options.static_dir = dir / "page";
  options.port = 0;
  auto created = WebServer::create(options);
  ASSERT_TRUE(created) << created.error().describe();
  auto& server = *created;
  ASSERT_TRUE(server->bind());
  std::thread thread([&] { EXPECT_TRUE(server->run()); });
  httplib::Client c("127.0.0.1", server->port());
  c.set_read_timeout(30, 0);
  for (int i = 0; i < 200 && !c.Get("/api/info"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const auto count = [&] {
    auto res = c.Get("/api/behaviors");
    return res && res->status == 200 ? json::parse(res->body).size() : 0u;
  };
  const auto info = [&] {
    auto res = c.Get("/api/info");
    return res ? json::parse(res->body) : json();
  };
  const std::size_t before = count();
  ASSERT_GT(before, 0u);
  const double loaded_at = info()["index"]["loaded_at"].get<double>();

  settings.inputs = {ps::test::cmu("asf-amc/14/14_06.amc"), ps::test::cmu("asf-amc/14/14_14.amc")};
  settings.rebuild = true;
  auto rebuilt = run_import(settings, nullptr);
  ASSERT_TRUE(rebuilt) << rebuilt.error().describe();
  std::size_t after = before;
  for (int i = 0; i < 100 && after == before; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    after = count();
  }
  EXPECT_GT(after, before);
  EXPECT_GT(info()["index"]["loaded_at"].get<double>(), loaded_at);

  // Not an index: the one loaded stays, and /api/info says why.
  std::ofstream(dir / "broken.db") << "not an index";
  std::filesystem::rename(dir / "broken.db", dir / "index.db");
  json said;
  for (int i = 0; i < 100 && !said.contains("reload_error"); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    said = info()["index"];
  }
  EXPECT_TRUE(said.contains("reload_error")) << said.dump();
  EXPECT_EQ(count(), after);

  server->stop();
  thread.join();
  server.reset();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ps::server::test
