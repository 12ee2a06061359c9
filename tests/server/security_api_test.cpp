// The server's defences over loopback: Host header (DNS rebinding), static folder
// escapes, POST origin / type / token, upload size, export by id only.
#include "server/server_fixture.hpp"

namespace ps::server::test {
namespace {

TEST_F(ServerTest, ForeignHostHeadersAreRefusedWhateverXForwardedHostSays) {
  const std::string port = std::to_string(server_->port());
  for (const std::string& host : std::vector<std::string>{"evil.example", "evil.example:" + port, "localhost:1", "127.0.0.1.evil.example",
                                 "attacker.localhost:" + port}) {
    auto res = client().Get("/api/behaviors", {{"Host", host}, {"X-Forwarded-Host", "localhost"}});
    ASSERT_TRUE(res) << host;
    EXPECT_EQ(res->status, 403) << host;
    EXPECT_EQ(res->body.find("\"id\""), std::string::npos) << host;
    auto page = client().Get("/", {{"Host", host}});
    ASSERT_TRUE(page);
    EXPECT_EQ(page->status, 403) << host;
    EXPECT_EQ(page->body.find(server_->token()), std::string::npos) << "token leaked to " << host;
  }
  for (const std::string& host : std::vector<std::string>{"localhost", "localhost:" + port, "127.0.0.1:" + port, "[::1]:" + port,
                                 "LOCALHOST:" + port}) {
    auto res = client().Get("/api/info", {{"Host", host}});
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200) << host;
  }
}

TEST_F(ServerTest, StaticServingCannotLeaveItsFolder) {
  auto page = client().Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find(server_->token()), std::string::npos) << "the page carries the token";
  auto js = client().Get("/sub/app.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_EQ(js->get_header_value("Content-Type").rfind("text/javascript", 0), 0u);

  for (const char* path :
       {"/../secret.txt", "/sub/../../secret.txt", "/%2e%2e/secret.txt", "/%2E%2E/secret.txt",
        "/sub/%2e%2e/%2e%2e/secret.txt", "/%2e%2e%5csecret.txt", "/sub%5c..%5c..%5csecret.txt",
        "/%252e%252e/secret.txt", "/%252e%252e%255csecret.txt", "/secret.txt%00.js", "/sub/app.js%00",
        "/%00", "/secret-link.txt", "/up/secret.txt", "/up/index.db", "/.%2e/secret.txt"}) {
    auto res = client().Get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_GE(res->status, 400) << path;
    EXPECT_EQ(res->body.find(kSecret), std::string::npos) << path;
  }
}

TEST_F(ServerTest, PostNeedsSameOriginJsonAndTheToken) {
  const std::string body = R"({"frames": []})";
  const auto port = std::to_string(server_->port());
  struct Case {
    httplib::Headers headers;
    std::string type;
    int status;
  };
  const std::vector<Case> cases = {
      {{{kTokenHeader, server_->token()}}, "application/json", 403},  // no Origin
      {{{"Origin", "http://evil.example"}, {kTokenHeader, server_->token()}}, "application/json", 403},
      {{{"Origin", "http://localhost:1"}, {kTokenHeader, server_->token()}}, "application/json", 403},
      {{{"Origin", "null"}, {kTokenHeader, server_->token()}}, "application/json", 403},
      {post_headers(), "text/plain", 415},
      {post_headers(), "application/x-www-form-urlencoded", 415},
      {{{"Origin", origin()}}, "application/json", 403},  // no token
      {{{"Origin", origin()}, {kTokenHeader, "0123456789abcdef0123456789abcdef"}}, "application/json", 403},
      {{{"Origin", "http://localhost:" + port}, {kTokenHeader, server_->token()}}, "application/json", 200},
      {post_headers(), "application/json; charset=utf-8", 200},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    auto res = client().Post("/api/live/frames", cases[i].headers, body, cases[i].type.c_str());
    ASSERT_TRUE(res) << i;
    EXPECT_EQ(res->status, cases[i].status) << "case " << i << ": " << res->body;
  }
  // Other methods are refused outright.
  auto del = client().Delete("/api/behaviors/1", post_headers());
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 405);
  // A body that is not JSON, or JSON of the wrong shape.
  auto bad = client().Post("/api/query", post_headers(), "{not json", "application/json");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  auto shape = post("/api/query", {{"take", 3}});
  ASSERT_TRUE(shape);
  EXPECT_EQ(shape->status, 400);
  EXPECT_NE(shape->body.find("take"), std::string::npos);
}

TEST_F(ServerTest, UploadsAboveTheLimitGet413) {
  const std::string big = nlohmann::json{{"take", std::string(600 * 1024, '#')}}.dump();
  auto res = client().Post("/api/query", post_headers(), big, "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 413);
  // Just under the limit is read (and rejected for what it is, not its size).
  const std::string under = nlohmann::json{{"take", std::string(400 * 1024, '#')}}.dump();
  auto ok = client().Post("/api/query", post_headers(), under, "application/json");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 400);
  EXPECT_NE(ok->body.find("upload.take.csv"), std::string::npos) << ok->body;
}

TEST_F(ServerTest, ExportOnlyByBehaviourIdOfTheIndex) {
  for (const char* path : {"/api/behaviors/999999/bvh", "/api/behaviors/0/bvh", "/api/behaviors/-1/bvh",
                           "/api/behaviors/1.bvh", "/api/behaviors/%2e%2e%2fsecret.txt/bvh",
                           "/api/behaviors/1/bvh?path=/etc/passwd&clip=../secret.txt"}) {
    auto res = client().Get(path);
    ASSERT_TRUE(res) << path;
    if (std::string(path).find("?path") != std::string::npos) {
      // Query parameters are ignored: it is still behaviour 1.
      EXPECT_EQ(res->status, 200);
      EXPECT_EQ(res->body.rfind("HIERARCHY", 0), 0u);
    } else {
      EXPECT_EQ(res->status, 404) << path;
    }
    EXPECT_EQ(res->body.find(kSecret), std::string::npos);
  }
}

}  // namespace
}  // namespace ps::server::test
