// One set of query defaults and one validation, for the command line and the web API
// alike (app/query_settings.hpp): the page is told the same defaults the CLI uses and
// only the methods the index can answer, and a bad setting gets the same message
// from both.
#include "app/query.hpp"
#include "cli/run_cli.hpp"
#include "server/server_fixture.hpp"

namespace ps::server::test {
namespace {

using nlohmann::json;

TEST(QuerySettingsValidation, EachBadFieldIsAUsageErrorNamingIt) {
  const struct {
    const char* what;
    QuerySettings settings;
  } cases[] = {
      {"unknown method 'nope'", [] { QuerySettings s; s.method = "nope"; return s; }()},
      {"top must be between 1 and", [] { QuerySettings s; s.top = 0; return s; }()},
      {"top must be between 1 and", [] { QuerySettings s; s.top = kMaxTop + 1; return s; }()},
      {"threads must be between", [] { QuerySettings s; s.threads = 0; return s; }()},
      {"what the index stores", [] { QuerySettings s; s.retrieval.subspace_dims = kPcaComponentsStored + 1; return s; }()},
      {"no limb listed", [] { QuerySettings s; s.limbs = LimbChoice{LimbChoice::Mode::listed, {}}; return s; }()},
      {"DSPM sample count", [] { QuerySettings s; s.retrieval.samples = 0; return s; }()},
  };
  for (const auto& c : cases) {
    const auto valid = c.settings.validate();
    ASSERT_FALSE(valid) << c.what;
    EXPECT_EQ(valid.error().kind, ErrorKind::usage) << c.what;
    EXPECT_NE(valid.error().message.find(c.what), std::string::npos) << valid.error().message;
  }
  EXPECT_TRUE(QuerySettings{}.validate());
}

TEST(QuerySettingsValidation, LimbsParseOnceAndReadBack) {
  for (const char* text : {"auto", "all", "left_arm,torso"}) {
    const auto limbs = LimbChoice::parse(text);
    ASSERT_TRUE(limbs) << text;
    EXPECT_EQ(limbs->text(), text);
    EXPECT_EQ(*LimbChoice::parse(limbs->text()), *limbs);
  }
  EXPECT_EQ(LimbChoice::parse("")->mode, LimbChoice::Mode::all);
  EXPECT_FALSE(LimbChoice::parse("tail"));
  EXPECT_FALSE(LimbChoice::parse("left_arm,left_arm"));
  const Eigen::VectorXf histogram = Eigen::VectorXf::LinSpaced(kFeatureDims, 0.1f, 1.0f);
  EXPECT_EQ(LimbChoice::all().weights(histogram).size(), 0);
  EXPECT_EQ(LimbChoice::automatic().weights(histogram), auto_limb_weights(histogram));
}

TEST_F(ServerTest, ThePageGetsTheCommandLinesDefaultsAndOnlyAnswerableMethods) {
  auto res = client().Get("/api/info");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  const json info = json::parse(res->body);
  const QuerySettings defaults;
  EXPECT_EQ(info["defaults"]["method"], defaults.method);
  EXPECT_EQ(info["defaults"]["method"], "fuse-dtw-msm");
  EXPECT_EQ(info["defaults"]["limbs"], "auto");
  EXPECT_EQ(info["defaults"]["jvh"], true);
  EXPECT_EQ(info["defaults"]["top"], defaults.top);
  // This index has no GP-LVM models: the page is not offered what it cannot answer.
  std::vector<std::string> methods = info["methods"];
  EXPECT_EQ(methods, (std::vector<std::string>{"dtw", "sm-pca", "msm", "dspm-pca", "fuse-dtw-msm", "fuse-dspm-msm"}));
  // An empty query body means the CLI's defaults: the same ranking as `query --json`.
  const json list = behaviors();
  const std::string take = take_text_of(list[4]);
  const auto path = dir_ / "defaults.take.csv";
  ASSERT_TRUE(write_file_atomic(path, take));
  auto page = post("/api/query", {{"take", take}});
  ASSERT_TRUE(page);
  ASSERT_EQ(page->status, 200) << page->body;
  const CliRun cli = run("query --db " + (dir_ / "index.db").string() + " --take " + path.string() + " --json");
  ASSERT_EQ(cli.status, 0) << cli.err;
  const json from_page = json::parse(page->body), from_cli = json::parse(cli.out);
  ASSERT_EQ(from_page.size(), from_cli.size());
  for (std::size_t i = 0; i < from_cli.size(); ++i) {
    EXPECT_EQ(from_page[i]["id"], from_cli[i]["id"]) << i;
    EXPECT_NEAR(from_page[i]["score"].get<double>(), from_cli[i]["score"].get<double>(), 1e-9);
  }
}

TEST_F(ServerTest, BadSettingsGetTheSameMessageFromTheCommandLineAndThePage) {
  const json list = behaviors();
  const std::string take = take_text_of(list[1]);
  const auto path = dir_ / "bad.take.csv";
  ASSERT_TRUE(write_file_atomic(path, take));
  const std::string db = (dir_ / "index.db").string();
  const struct {
    json body;
    std::string args;
    int http, exit;
  } cases[] = {
      {{{"method", "nope"}}, "--method nope", 400, 2},
      {{{"limbs", "tail"}}, "--limbs tail", 400, 2},
      {{{"top", 0}}, "--top 0", 400, 2},
      {{{"top", kMaxTop + 1}}, "--top " + std::to_string(kMaxTop + 1), 400, 2},
      {{{"method", "dspm-gplvm"}}, "--method dspm-gplvm", 422, 5},
  };
  for (const auto& c : cases) {
    json body = c.body;
    body["take"] = take;
    auto page = post("/api/query", body);
    ASSERT_TRUE(page);
    EXPECT_EQ(page->status, c.http) << c.args << ": " << page->body;
    const std::string message = json::parse(page->body)["error"];
    const CliRun cli = run("query --db " + db + " --take " + path.string() + " " + c.args);
    EXPECT_EQ(cli.status, c.exit) << c.args << ": " << cli.err;
    EXPECT_NE(cli.err.find(message), std::string::npos) << c.args << "\n page: " << message << "\n cli: " << cli.err;
  }
}

}  // namespace
}  // namespace ps::server::test
