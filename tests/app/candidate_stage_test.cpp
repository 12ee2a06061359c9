// The candidate stage in the query path (app/query_file.hpp's load_candidates,
// app/query.hpp's candidate_stage) on real CMU clips: load_index builds the candidate
// index for large enough sets, writes it beside the index and opens it next time; a
// damaged, cut short or stale pair is never used; queries with the stage rank only
// what it keeps and, keeping every behaviour, exactly as without it.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>

#include "app/import.hpp"
#include "app/query.hpp"
#include "app/query_file.hpp"
#include "cli/run_cli.hpp"
#include "support/data.hpp"
#include "support/scratch_dir.hpp"

namespace ps {
namespace {

class CandidateStageTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ImportSettings settings;
    settings.inputs = {test::cmu("asf-amc/14"), test::cmu("asf-amc/02"), test::cmu("asf-amc/13")};
    settings.db = db();
    const auto report = run_import(settings, nullptr);
    ASSERT_TRUE(report) << report.error().describe();
  }
  static void TearDownTestSuite() { scratch_.reset(); }
  static std::filesystem::path db() { return scratch_->path() / "index.db"; }
  static std::filesystem::path file() { return candidate_file_path(db()); }
  static std::filesystem::path graph() { return std::filesystem::path(file().string() + ".graph"); }

  static LoadedIndex load(int candidates_from) {
    auto index = Index::open(db(), false);
    EXPECT_TRUE(index) << index.error().describe();
    LoadOptions options;
    options.candidates_from = candidates_from;
    auto loaded = load_index(*index, {}, options);
    EXPECT_TRUE(loaded) << loaded.error().describe();
    return std::move(*loaded);
  }

  static std::vector<std::int64_t> ids(const LoadedIndex& index, const QuerySettings& settings) {
    auto hits = run_take_query(index, test::source_dir() / "examples/jumping-jacks.take.csv", settings);
    EXPECT_TRUE(hits) << hits.error().describe();
    std::vector<std::int64_t> out;
    if (hits) {
      for (const QueryHit& hit : *hits) out.push_back(hit.behavior.id);
    }
    return out;
  }

  static inline std::unique_ptr<test::ScratchDir> scratch_ = std::make_unique<test::ScratchDir>("candidate_stage");
};

TEST_F(CandidateStageTest, LargeEnoughSetsGetOneWrittenBesideTheIndexAndOpenedNextTime) {
  std::filesystem::remove(file());
  std::filesystem::remove(graph());
  const LoadedIndex small = load(kCandidateStageFrom);
  ASSERT_LT(small.set->size(), kCandidateStageFrom);
  EXPECT_EQ(small.candidates, nullptr);
  EXPECT_FALSE(std::filesystem::exists(file()));
  EXPECT_FALSE(candidate_stage(small, QuerySettings{}).on());

  const LoadedIndex built = load(1);
  ASSERT_NE(built.candidates, nullptr);
  EXPECT_EQ(built.candidates->size(), built.set->size());
  ASSERT_TRUE(std::filesystem::exists(file()));
  ASSERT_TRUE(std::filesystem::exists(graph()));
  const auto written = std::filesystem::last_write_time(file());
  const LoadedIndex opened = load(1);
  ASSERT_NE(opened.candidates, nullptr);
  EXPECT_EQ(std::filesystem::last_write_time(file()), written);  // opened, not built again
  const RetrievalModel probe = built.set->as_query(3);
  EXPECT_EQ(built.candidates->nearest(probe, 12), opened.candidates->nearest(probe, 12));

  // The stage: automatic for DTW and the default fusion, none for the subspace methods.
  QuerySettings settings;
  EXPECT_TRUE(candidate_stage(opened, settings).on());
  settings.method = "msm";
  EXPECT_FALSE(candidate_stage(opened, settings).on());
  settings.candidates = 20;
  EXPECT_EQ(candidate_stage(opened, settings).count, 20);
  settings.candidates = 0;
  settings.method = "dtw";
  EXPECT_FALSE(candidate_stage(opened, settings).on());
}

TEST_F(CandidateStageTest, KeepingEveryBehaviourRanksAsWithoutAndFewerRankOnlyThose) {
  const LoadedIndex index = load(1);
  ASSERT_NE(index.candidates, nullptr);
  for (const char* method : {"dtw", "fuse-dtw-msm", "msm"}) {
    QuerySettings off;
    off.method = method;
    off.top = 15;
    off.candidates = 0;
    QuerySettings all = off;
    all.candidates = index.set->size();
    const auto without = ids(index, off);
    ASSERT_EQ(without.size(), 15u);
    EXPECT_EQ(ids(index, all), without) << method;
  }
  // DTW among 30: every hit is one of the 30 nearest the take's pose sequence.
  auto read = read_take(test::source_dir() / "examples/jumping-jacks.take.csv");
  ASSERT_TRUE(read);
  auto models = take_models(index, *read, false);
  ASSERT_TRUE(models);
  const std::vector<int> kept = index.candidates->nearest(*models, 30);
  QuerySettings few;
  few.method = "dtw";
  few.top = 100;
  few.candidates = 30;
  auto hits = run_take_query(index, *read, few);
  ASSERT_TRUE(hits) << hits.error().describe();
  EXPECT_EQ(hits->size(), kept.size());
  for (const QueryHit& hit : *hits) {
    EXPECT_TRUE(std::binary_search(kept.begin(), kept.end(), hit.match.index)) << hit.match.index;
  }
  // The jumping jacks are still found first.
  QuerySettings off = few;
  off.candidates = 0;
  auto full = run_take_query(index, *read, off);
  ASSERT_TRUE(full);
  EXPECT_EQ(hits->front().behavior.id, full->front().behavior.id);
}

TEST_F(CandidateStageTest, ADamagedStaleOrCutShortPairIsNotUsedAndIsWrittenAnew) {
  const LoadedIndex first = load(1);
  ASSERT_NE(first.candidates, nullptr);
  const auto read = [](const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const auto put = [](const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  };
  const std::string header = read(file()), blob = read(graph());
  // The key load_index wrote it for, from the header (magic 8 bytes, version 4, the
  // key's length 4, the key), so that open() reaches each check below.
  ASSERT_GT(header.size(), 16u);
  std::uint32_t key_size = 0;
  std::memcpy(&key_size, header.data() + 12, sizeof(key_size));
  ASSERT_LT(key_size, header.size() - 16);
  const std::string key = header.substr(16, key_size);
  ASSERT_TRUE(CandidateIndex::open(file(), key, first.set->size()));  // intact: usable
  struct Case {
    const char* what;
    std::filesystem::path path;
    std::string bytes;
    const char* says;  // in the error
  };
  std::string flipped = blob;
  flipped[blob.size() / 2] = static_cast<char>(flipped[blob.size() / 2] ^ 0x5a);
  std::string flipped_header = header;
  flipped_header[header.size() / 2] = static_cast<char>(flipped_header[header.size() / 2] ^ 0x5a);
  for (const Case& c : {Case{"graph damaged", graph(), flipped, ".graph: does not match"},
                        Case{"graph cut short", graph(), blob.substr(0, blob.size() / 3), ".graph: does not match"},
                        Case{"header damaged", file(), flipped_header, "checksum"},
                        Case{"header cut short", file(), header.substr(0, header.size() - 9), "checksum"},
                        Case{"not an index", file(), "hello", "not a candidate index"}}) {
    put(c.path, c.bytes);
    // Opened directly: a located bad_input error saying what is wrong, never a crash.
    auto opened = CandidateIndex::open(file(), key, first.set->size());
    ASSERT_FALSE(opened) << c.what;
    EXPECT_EQ(opened.error().kind, ErrorKind::bad_input) << c.what;
    EXPECT_NE(opened.error().describe().find("candidates"), std::string::npos) << opened.error().describe();
    EXPECT_NE(opened.error().describe().find(c.says), std::string::npos) << c.what << ": " << opened.error().describe();
    // Loaded: built and written anew, then usable.
    const LoadedIndex again = load(1);
    ASSERT_NE(again.candidates, nullptr) << c.what;
    EXPECT_EQ(read(file()), header) << c.what;
    EXPECT_EQ(read(graph()), blob) << c.what;
  }
  // Stale: another key or another size.
  ASSERT_TRUE(CandidateIndex::open(file(), key, first.set->size()));  // rewritten whole
  for (const auto& [other_key, size] : {std::pair{std::string("another key"), first.set->size()},
                                        std::pair{key, first.set->size() + 1}}) {
    auto stale = CandidateIndex::open(file(), other_key, size);
    ASSERT_FALSE(stale);
    EXPECT_EQ(stale.error().kind, ErrorKind::bad_input);
    EXPECT_NE(stale.error().message.find("stale"), std::string::npos) << stale.error().message;
  }
  // The graph gone: built anew by the load; both gone: an io error from open.
  std::filesystem::remove(graph());
  ASSERT_NE(load(1).candidates, nullptr);
  EXPECT_EQ(read(graph()), blob);
  std::filesystem::remove(graph());
  std::filesystem::remove(file());
  auto absent = CandidateIndex::open(file(), key, first.set->size());
  ASSERT_FALSE(absent);
  EXPECT_EQ(absent.error().kind, ErrorKind::io);
}

TEST_F(CandidateStageTest, QueryAndEvalTakeTheOption) {
  const std::string take = (test::source_dir() / "examples/jumping-jacks.take.csv").string();
  const CliRun staged = run("query --db " + db().string() + " --take " + take + " --candidates 25 --json");
  ASSERT_EQ(staged.status, 0) << staged.err;
  EXPECT_NE(staged.out.find("\"rank\": 1"), std::string::npos) << staged.out;
  const CliRun bad = run("query --db " + db().string() + " --take " + take + " --candidates -2");
  EXPECT_EQ(bad.status, 2) << bad.err;
  EXPECT_NE(bad.err.find("candidates"), std::string::npos) << bad.err;
  const CliRun eval = run("eval --db " + db().string() + " --methods dtw --no-auto-limbs --targets 6 --candidates 25 --json");
  ASSERT_EQ(eval.status, 0) << eval.err;
  EXPECT_NE(eval.out.find("mean_rank"), std::string::npos);
}

}  // namespace
}  // namespace ps
